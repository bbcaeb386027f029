# libcrfaker.so: the program's libGL. Exports every gl*/glX* entry point of the API description,
# and EGL 1.5 on X11 (faker_egl.cpp), emulated on those GLX entry points.
add_library(crfaker SHARED faker.cpp faker_egl.cpp faker_egl_configs.cpp ${TESSERA_GEN_DIR}/faker_entrypoints.cpp)
set_source_files_properties(${TESSERA_GEN_DIR}/faker_entrypoints.cpp PROPERTIES GENERATED TRUE)
add_dependencies(crfaker tessera_generated)
target_include_directories(crfaker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crfaker PRIVATE tessera_spu X11::X11 ${CMAKE_DL_LIBS})
if(NOT TESSERA_FUZZ)
  target_link_options(crfaker PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(crfaker PROPERTIES PREFIX "lib")

# build/lib/gl: a libGL.so.1 and libGL.so that are the faker, for LD_LIBRARY_PATH use.
add_custom_command(TARGET crfaker POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/gl
  COMMAND ${CMAKE_COMMAND} -E create_symlink ../libcrfaker.so ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/gl/libGL.so.1
  COMMAND ${CMAKE_COMMAND} -E create_symlink ../libcrfaker.so ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/gl/libGL.so
  VERBATIM)
