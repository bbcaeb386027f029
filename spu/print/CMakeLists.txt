tessera_add_spu(print print_spu.cpp ${TESSERA_PRINT_FUNCTIONS})
target_include_directories(printspu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_source_files_properties(${TESSERA_PRINT_FUNCTIONS} PROPERTIES GENERATED TRUE)
add_dependencies(printspu tessera_generated)
