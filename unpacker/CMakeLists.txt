# The validating decoder: hand-written framing and checks, generated per-command decoders.
add_library(tessera_unpacker STATIC src/unpacker.cpp src/protocol_decoders.cpp src/pixel_decoders.cpp src/program_decoders.cpp src/list_decoders.cpp ${TESSERA_GEN_DIR}/unpacker_generated.cpp)
set_source_files_properties(${TESSERA_GEN_DIR}/unpacker_generated.cpp PROPERTIES GENERATED TRUE)
add_dependencies(tessera_unpacker tessera_generated)
target_include_directories(tessera_unpacker PUBLIC include)
# codec.h is shared with the packer, so both compute every size the same way.
target_link_libraries(tessera_unpacker PUBLIC tessera_dispatch tessera_packer)
