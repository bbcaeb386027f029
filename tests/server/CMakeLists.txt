find_package(GTest REQUIRED)

# The server's scheduler and per-client tables, without sockets: streams are threads here.
add_executable(server_tests scheduler_test.cpp client_memory_test.cpp
                            ${CMAKE_SOURCE_DIR}/server/src/scheduler.cpp
                            ${CMAKE_SOURCE_DIR}/server/src/session_table.cpp
                            ${CMAKE_SOURCE_DIR}/server/src/client_memory.cpp)
target_include_directories(server_tests PRIVATE ${CMAKE_SOURCE_DIR}/server/src)
target_link_libraries(server_tests PRIVATE tessera_unpacker tessera_spu tessera_net GTest::gtest_main Threads::Threads)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
