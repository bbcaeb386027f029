# The render SPU: the terminal SPU of a server-side chain (Mesa OSMesa or EGL, or the system
# GLX on an X display).
find_path(TESSERA_OSMESA_INCLUDE_DIR GL/osmesa.h)
find_library(TESSERA_OSMESA_LIBRARY OSMesa)
if(NOT TESSERA_OSMESA_INCLUDE_DIR OR NOT TESSERA_OSMESA_LIBRARY)
  message(FATAL_ERROR "OSMesa not found: install the Debian package libosmesa6-dev")
endif()
find_package(OpenGL REQUIRED COMPONENTS EGL)

tessera_add_spu(render render_spu.cpp color_index_clip.cpp uniform_query.cpp osmesa_backend.cpp osmesa_handover.cpp egl_backend.cpp egl_framebuffer0.cpp egl_multisample.cpp immediate_flush.cpp glx_backend.cpp auto_backend.cpp
                mesa_names.cpp)
target_include_directories(renderspu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                             ${TESSERA_OSMESA_INCLUDE_DIR})
target_link_libraries(renderspu PRIVATE tessera_png ${TESSERA_OSMESA_LIBRARY} OpenGL::EGL
                                        X11::X11 ${CMAKE_DL_LIBS})
