# The conformance run (README.md here): piglit directly, through one server and through a
# 2x2 wall, about an hour and a half. Label `conformance`, which tools/setup/test.sh leaves
# out unless asked for:  TESSERA_TEST_LABELS=conformance bash tools/setup/test.sh
add_test(NAME conformance.piglit
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --out ${CMAKE_CURRENT_BINARY_DIR}/run)
set_tests_properties(conformance.piglit PROPERTIES
  LABELS conformance
  ENVIRONMENT "TESSERA_BUILD_DIR=${CMAKE_BINARY_DIR};TESSERA_FAKER=${CMAKE_BINARY_DIR}/lib/libcrfaker.so;TESSERA_SPU_DIR=${CMAKE_BINARY_DIR}/lib/spu;TESSERA_CRSERVER=$<TARGET_FILE:crserver>"
  SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE
  TIMEOUT 10800)
