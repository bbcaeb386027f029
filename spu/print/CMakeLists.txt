tessera_add_spu(print print_spu.cpp ${TESSERA_PRINT_FUNCTIONS})
target_include_directories(printspu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# 3400 small generated functions: without these, this one file takes minutes to compile with
# -O2 -g; printing is never the fast path.
set_source_files_properties(${TESSERA_PRINT_FUNCTIONS} PROPERTIES GENERATED TRUE
                            COMPILE_OPTIONS "-O1;-g0")
add_dependencies(printspu tessera_generated)
