# The application side of a stream, shared by pack (one server) and tilesort (a wall): the
# generated encoders, client arrays, pixel transfer, GLX answers, opening a server stream.
add_library(tessera_pack_client STATIC client_side.cpp glx_frontend.cpp server_connect.cpp
            client_arrays.cpp client_arrays_instanced.cpp client_arrays_queries.cpp fb_configs.cpp pixel_commands.cpp render_mode.cpp sync_objects.cpp
            client_queries.cpp mapped_buffers.cpp persistent_maps.cpp begin_end.cpp debug_strings.cpp
            window_show.cpp glx_pixmaps.cpp glx_query_renderer.cpp
            ${TESSERA_GEN_DIR}/pack_functions.cpp)
set_source_files_properties(${TESSERA_GEN_DIR}/pack_functions.cpp PROPERTIES GENERATED TRUE)
add_dependencies(tessera_pack_client tessera_generated)
target_include_directories(tessera_pack_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_pack_client PUBLIC tessera_spu tessera_packer tessera_net X11::X11 X11::xcb
                                                 tessera_local_glx)

tessera_add_spu(pack pack_spu.cpp)
target_link_libraries(packspu PRIVATE tessera_pack_client)
