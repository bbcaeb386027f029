# Linked against libGL.so.1 by name, not through FindOpenGL's GLVND targets (libOpenGL.so.0 +
# libGLX.so.0): the LD_LIBRARY_PATH mode of the faker replaces libGL.so.1, and only a program
# that needs libGL.so.1 exercises it.
add_executable(tessera-testdraw testdraw.cpp)
target_link_libraries(tessera-testdraw PRIVATE GL X11::X11 tessera_png)
