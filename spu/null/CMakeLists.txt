tessera_add_spu(null null_spu.cpp)
target_link_libraries(nullspu PRIVATE X11::X11)
target_link_libraries(nullspu PRIVATE tessera_local_glx)
