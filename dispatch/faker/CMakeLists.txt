# libcrfaker.so: the program's libGL. Exports every gl*/glX* entry point of the API description,
# and EGL 1.5 on X11 (faker_egl.cpp), emulated on those GLX entry points,
# and the glvnd vendor entry points (faker_glvnd.cpp).
add_library(crfaker SHARED faker.cpp faker_egl.cpp faker_egl_configs.cpp faker_egl_sync.cpp
            faker_glvnd.cpp
            ${TESSERA_GEN_DIR}/faker_entrypoints.cpp)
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

# build/lib/glvnd: the faker as glvnd's GLX vendor "tessera" (__GLX_VENDOR_LIBRARY_NAME=tessera
# with this folder on LD_LIBRARY_PATH) and as an EGL vendor (__EGL_VENDOR_LIBRARY_FILENAMES=
# build/lib/glvnd/egl_vendor.d/50_tessera.json), for programs LD_PRELOAD does not reach.
set(TESSERA_GLVND_DIR ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/glvnd)
add_custom_command(TARGET crfaker POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TESSERA_GLVND_DIR}/egl_vendor.d
  COMMAND ${CMAKE_COMMAND} -E create_symlink ../libcrfaker.so ${TESSERA_GLVND_DIR}/libGLX_tessera.so.0
  COMMAND ${CMAKE_COMMAND} -E create_symlink ../libcrfaker.so ${TESSERA_GLVND_DIR}/libEGL_tessera.so.0
  VERBATIM)
file(WRITE ${TESSERA_GLVND_DIR}/egl_vendor.d/50_tessera.json
     "{\n  \"file_format_version\" : \"1.0.0\",\n  \"ICD\" : {\n    \"library_path\" : \"${TESSERA_GLVND_DIR}/libEGL_tessera.so.0\"\n  }\n}\n")
