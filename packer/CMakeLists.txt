# The encoder: hand-written buffer management, generated per-command encoders.
add_library(tessera_packer STATIC src/packer.cpp src/pixels.cpp ${TESSERA_GEN_DIR}/packer_generated.cpp)
set_source_files_properties(${TESSERA_GEN_DIR}/packer_generated.cpp PROPERTIES GENERATED TRUE)
add_dependencies(tessera_packer tessera_generated)
target_include_directories(tessera_packer PUBLIC include)
target_link_libraries(tessera_packer PUBLIC tessera_dispatch)
