# Linked against libGL.so.1 by name, not through FindOpenGL's GLVND targets (libOpenGL.so.0 +
# libGLX.so.0): the LD_LIBRARY_PATH mode of the faker replaces libGL.so.1, and only a program
# that needs libGL.so.1 exercises it.
add_executable(tessera-testdraw testdraw.cpp)
target_link_libraries(tessera-testdraw PRIVATE GL X11::X11 tessera_png)
# GL/tessera_cr.h, Tessera's GL_CR_* tokens, as a program would use them (the perf scene).
target_include_directories(tessera-testdraw PRIVATE ${CMAKE_SOURCE_DIR}/sdk/include)

add_executable(tessera-wallscene wallscene.cpp)
target_link_libraries(tessera-wallscene PRIVATE GL X11::X11 tessera_png)
target_include_directories(tessera-wallscene PRIVATE ${CMAKE_SOURCE_DIR}/sdk/include)

add_executable(tessera-threads threads.cpp)
target_link_libraries(tessera-threads PRIVATE GL X11::X11 tessera_png Threads::Threads)

add_executable(tessera-glx-pixmap glx_pixmap.cpp)
target_link_libraries(tessera-glx-pixmap PRIVATE GL EGL X11::X11 tessera_png)

add_executable(tessera-ranks ranks.cpp)
target_link_libraries(tessera-ranks PRIVATE GL X11::X11)
target_include_directories(tessera-ranks PRIVATE ${CMAKE_SOURCE_DIR}/sdk/include)

# Linked the other way on purpose: to glvnd's libOpenGL.so.0 and libGLX.so.0 only, never
# libGL.so.1 (integration.glvnd: the faker as a glvnd vendor library).
add_executable(tessera-glvnd-probe glvnd_probe.cpp)
target_link_libraries(tessera-glvnd-probe PRIVATE OpenGL GLX X11::X11 tessera_png
                                                  ${CMAKE_DL_LIBS})

# Many short-lived clients of one crserver, ending in every way a client can (integration.soak).
add_executable(tessera-soak soak.cpp)
target_link_libraries(tessera-soak PRIVATE tessera_net tessera_packer Threads::Threads)

# A client that asks for more texture and buffer memory than the server's cap
# (integration.memory_cap).
add_executable(tessera-memory-cap memory_cap.cpp)
target_link_libraries(tessera-memory-cap PRIVATE GL X11::X11)
