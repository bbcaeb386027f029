find_package(GTest REQUIRED)

add_executable(unit_tests registry_test.cpp chain_test.cpp faker_test.cpp server_slots_test.cpp)
target_link_libraries(unit_tests PRIVATE tessera_spu GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(unit_tests PRIVATE
  TESSERA_GL_XML="${KHRONOS_GL_XML}" TESSERA_GLX_XML="${KHRONOS_GLX_XML}"
  TESSERA_SPU_DIR="${TESSERA_SPU_DIR}" TESSERA_FAKER_PATH="$<TARGET_FILE:crfaker>"
  TESSERA_SYSTEM_GL="${TESSERA_SYSTEM_GL}")
add_dependencies(unit_tests crfaker nullspu printspu passthroughspu)
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
