find_package(GTest REQUIRED)

# The configuration file: every example in conf/ loads, and each kind of mistake gives its
# message (file, line, key, value, what is allowed). SPU names and options are checked
# against the real modules of this build.
add_executable(config_tests config_test.cpp)
target_link_libraries(config_tests PRIVATE tessera_config GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(config_tests PRIVATE
  TESSERA_SPU_DIR="${TESSERA_SPU_DIR}" TESSERA_CONF_DIR="${CMAKE_SOURCE_DIR}/conf")
add_dependencies(config_tests nullspu printspu passthroughspu packspu renderspu)
gtest_discover_tests(config_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
