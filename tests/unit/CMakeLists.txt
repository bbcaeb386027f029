find_package(GTest REQUIRED)

add_executable(unit_tests registry_test.cpp chain_test.cpp faker_test.cpp server_slots_test.cpp)
target_link_libraries(unit_tests PRIVATE tessera_spu GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(unit_tests PRIVATE
  TESSERA_GL_XML="${KHRONOS_GL_XML}" TESSERA_GLX_XML="${KHRONOS_GLX_XML}"
  TESSERA_SPU_DIR="${TESSERA_SPU_DIR}" TESSERA_FAKER_PATH="$<TARGET_FILE:crfaker>"
  TESSERA_SYSTEM_GL="${TESSERA_SYSTEM_GL}")
add_dependencies(unit_tests crfaker nullspu printspu passthroughspu packspu)
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# docs/commands.md must say what the code does: made again from a real pack SPU and compared.
add_test(NAME unit.commands_table
         COMMAND bash -c "set -e; t=$(mktemp -d); trap 'rm -rf $t' EXIT; \
\"$1\" --spu-dir \"$2\" > $t/slots.tsv; \
/usr/bin/python3 \"$3/dispatch/gen/command_table.py\" --slots $t/slots.tsv --out $t/commands.md; \
diff -u \"$3/docs/commands.md\" $t/commands.md || { echo 'docs/commands.md is stale: see its first lines to regenerate it'; exit 1; }"
                 bash $<TARGET_FILE:crcommands> ${TESSERA_SPU_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(unit.commands_table PROPERTIES LABELS unit)
