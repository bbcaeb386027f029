tessera_add_spu(tilesort tilesort_spu.cpp tiles.cpp bounds.cpp router.cpp retained.cpp strip.cpp
                known_state.cpp frag_coord.cpp level_formats.cpp mural_image.cpp
                sync_wrap.cpp thread_turns.cpp)
target_include_directories(tilesortspu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tilesortspu PRIVATE tessera_pack_client)
