# The API description and everything generated from it.
set(GEN_DIR ${CMAKE_BINARY_DIR}/generated/dispatch)
set(GEN_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/gen/generate.py ${CMAKE_CURRENT_SOURCE_DIR}/gen/apispec.py
    ${CMAKE_CURRENT_SOURCE_DIR}/gen/codec.py)
set(GEN_INPUTS ${KHRONOS_GL_XML} ${KHRONOS_GLX_XML}
    ${CMAKE_CURRENT_SOURCE_DIR}/spec/overlay.toml ${CMAKE_CURRENT_SOURCE_DIR}/spec/opcodes.txt)
set(GEN_OUTPUTS
    ${GEN_DIR}/include/tessera/gl_types.h
    ${GEN_DIR}/include/tessera/dispatch_table.h
    ${GEN_DIR}/include/tessera/command_list.h
    ${GEN_DIR}/commands.cpp
    ${GEN_DIR}/enum_names.cpp
    ${GEN_DIR}/get_counts.cpp
    ${GEN_DIR}/faker_entrypoints.cpp
    ${GEN_DIR}/print_functions.cpp
    ${GEN_DIR}/include/tessera/packer/generated.h
    ${GEN_DIR}/packer_generated.cpp
    ${GEN_DIR}/unpacker_generated.cpp
    ${GEN_DIR}/pack_functions.cpp
    ${GEN_DIR}/codec_roundtrip_test.cpp)
add_custom_command(
  OUTPUT ${GEN_OUTPUTS}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen/generate.py --out ${GEN_DIR}
          --gl-xml ${KHRONOS_GL_XML} --glx-xml ${KHRONOS_GLX_XML}
  DEPENDS ${GEN_SCRIPTS} ${GEN_INPUTS}
  COMMENT "Generating the dispatch layer from the API description"
  VERBATIM)
add_custom_target(tessera_generated DEPENDS ${GEN_OUTPUTS})
set(TESSERA_GEN_DIR ${GEN_DIR})
set(TESSERA_GEN_DIR ${GEN_DIR} PARENT_SCOPE)
set(TESSERA_PRINT_FUNCTIONS ${GEN_DIR}/print_functions.cpp PARENT_SCOPE)

# The dispatch library: command table, enum names, thunk tables. Static and PIC: the faker,
# the SPUs and the tests each link their own copy.
add_library(tessera_dispatch STATIC
  ${GEN_DIR}/commands.cpp
  ${GEN_DIR}/enum_names.cpp
  ${GEN_DIR}/get_counts.cpp
  src/tables.cpp
  src/real_gl.cpp)
add_dependencies(tessera_dispatch tessera_generated)
target_include_directories(tessera_dispatch PUBLIC include ${GEN_DIR}/include)
target_link_libraries(tessera_dispatch PUBLIC tessera_common ${CMAKE_DL_LIBS})
target_compile_definitions(tessera_dispatch PRIVATE TESSERA_SYSTEM_GL="${TESSERA_SYSTEM_GL}")

add_subdirectory(faker)
