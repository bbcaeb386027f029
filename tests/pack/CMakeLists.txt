find_package(GTest REQUIRED)

add_executable(pack_tests begin_end_test.cpp server_connect_test.cpp)
target_link_libraries(pack_tests PRIVATE tessera_pack_client GTest::gtest_main)
gtest_discover_tests(pack_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
