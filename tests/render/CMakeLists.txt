find_package(GTest REQUIRED)

# The render SPU in-process, loaded from build/lib/spu the way a server loads it.
add_executable(render_tests render_test.cpp)
target_include_directories(render_tests PRIVATE ${CMAKE_SOURCE_DIR}/spu/render)
target_link_libraries(render_tests PRIVATE tessera_spu tessera_png GTest::gtest_main
                                           Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(render_tests PRIVATE TESSERA_SPU_DIR="${TESSERA_SPU_DIR}")
add_dependencies(render_tests renderspu)
gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
