find_package(GTest REQUIRED)

add_executable(scenegraph_tests
  math_test.cpp
  order_test.cpp
  octmesh_test.cpp
  parallel_test.cpp
  volume_test.cpp)
target_link_libraries(scenegraph_tests PRIVATE tessera_volren_data tessera_scenegraph
                      GTest::gtest_main)
gtest_discover_tests(scenegraph_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
