# tessera_scenegraph: a minimal OpenRM-like scene graph for parallel programs on Tessera, and
# tessera-volren, the parallel volume renderer of the 2003 paper built on it
# (docs/scenegraph.md).

# Linked against libGL.so.1 by name (as tests/programs): the faker replaces it, by preload or
# library path, and the same binary runs directly on the system GL.
add_library(tessera_scenegraph STATIC
  src/math.cpp
  src/node.cpp
  src/octmesh.cpp
  src/parallel.cpp
  src/renderer.cpp)
target_include_directories(tessera_scenegraph PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/sdk/include)
target_link_libraries(tessera_scenegraph PUBLIC GL X11::X11 ${CMAKE_DL_LIBS})

# The renderer's data side (field, blocks, transfer function), without GL, for unit tests.
add_library(tessera_volren_data STATIC apps/volume.cpp)
target_include_directories(tessera_volren_data PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/apps)
target_link_libraries(tessera_volren_data PUBLIC tessera_scenegraph)

add_executable(tessera-volren apps/volren.cpp)
target_link_libraries(tessera-volren PRIVATE tessera_volren_data tessera_scenegraph tessera_png)

add_subdirectory(tests)
