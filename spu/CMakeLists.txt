# The SPU interface and loader, linked into every process that runs a chain.
add_library(tessera_spu STATIC loader/options.cpp loader/chain.cpp loader/server_slots.cpp)
target_include_directories(tessera_spu PUBLIC include)
target_link_libraries(tessera_spu PUBLIC tessera_dispatch)

# GLX answered locally, for SPUs that stand in for a GLX server (null, pack).
add_library(tessera_local_glx STATIC glx/local_glx.cpp)
target_include_directories(tessera_local_glx PUBLIC glx)
target_link_libraries(tessera_local_glx PUBLIC tessera_dispatch X11::X11)

# tessera_add_spu(NAME sources...): an SPU module, build/lib/spu/lib<NAME>spu.so.
function(tessera_add_spu name)
  add_library(${name}spu MODULE ${ARGN})
  target_link_libraries(${name}spu PRIVATE tessera_spu)
  set_target_properties(${name}spu PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${TESSERA_SPU_DIR}
                                              PREFIX "lib")
  if(NOT TESSERA_FUZZ)
    target_link_options(${name}spu PRIVATE -Wl,--no-undefined)
  endif()
endfunction()

add_subdirectory(passthrough)
add_subdirectory(print)
add_subdirectory(null)
add_subdirectory(pack)
add_subdirectory(render)
add_subdirectory(tilesort)
add_subdirectory(perf)
