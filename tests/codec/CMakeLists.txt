find_package(GTest REQUIRED)
add_executable(codec_tests codec_test.cpp pixels_test.cpp ${TESSERA_GEN_DIR}/codec_roundtrip_test.cpp)
set_source_files_properties(${TESSERA_GEN_DIR}/codec_roundtrip_test.cpp PROPERTIES GENERATED TRUE
                            COMPILE_OPTIONS "-O0;-g0")
target_include_directories(codec_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(codec_tests PRIVATE tessera_unpacker tessera_packer tessera_spu GTest::gtest_main)
target_compile_definitions(codec_tests PRIVATE TESSERA_SPU_DIR="${TESSERA_SPU_DIR}")
add_dependencies(codec_tests nullspu packspu)
gtest_discover_tests(codec_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
