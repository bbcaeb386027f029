# The parts of tilesort that are plain logic: the layout (and the barrier counts it gives)
# the state it answers queries from, the matrices it follows, and the turns its callers'
# threads take.
find_package(GTest REQUIRED)
add_executable(tilesort_tests tilesort_test.cpp thread_turns_test.cpp
                              ${CMAKE_SOURCE_DIR}/spu/tilesort/tiles.cpp
                              ${CMAKE_SOURCE_DIR}/spu/tilesort/known_state.cpp
                              ${CMAKE_SOURCE_DIR}/spu/tilesort/frag_coord.cpp
                              ${CMAKE_SOURCE_DIR}/spu/tilesort/bounds.cpp
                              ${CMAKE_SOURCE_DIR}/spu/tilesort/strip.cpp
                              ${CMAKE_SOURCE_DIR}/spu/tilesort/level_formats.cpp
                              ${CMAKE_SOURCE_DIR}/spu/tilesort/thread_turns.cpp)
target_include_directories(tilesort_tests PRIVATE ${CMAKE_SOURCE_DIR}/spu/tilesort)
target_link_libraries(tilesort_tests PRIVATE tessera_spu GTest::gtest_main)
gtest_discover_tests(tilesort_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
