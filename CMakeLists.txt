cmake_minimum_required(VERSION 3.25)
project(Tessera VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_C_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
add_compile_options(-Wall -Wextra -Werror)

# Sanitizer builds (docs/hardening.md): "address,undefined" or "thread", in a build
# directory of their own (tools/setup/sanitize.sh). Every target gets them, the faker and
# the SPU modules too, so a report can come from any of them. UBSan does not recover: a test
# that hits undefined behaviour fails instead of printing a line nobody reads.
set(TESSERA_SANITIZE "" CACHE STRING "sanitizers to build with: address,undefined or thread")
if(TESSERA_SANITIZE)
  add_compile_options(-fsanitize=${TESSERA_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${TESSERA_SANITIZE})
  if(TESSERA_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  # GCC's manual warns that the sanitizers' instrumentation makes -Wmaybe-uninitialized report
  # what is not so: GCC 12 reports libstdc++'s own <regex> under ASan. The normal build keeps
  # the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

# libFuzzer targets (tests/fuzz, bench/fuzz.sh), clang only: everything is built with ASan,
# UBSan and coverage for the fuzzer, in a build directory of its own. clang links the
# sanitizer runtimes into executables only, so modules resolve them at load time from the
# fuzz target (no -Wl,--no-undefined for them here).
option(TESSERA_FUZZ "build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(TESSERA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TESSERA_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Programs in build/bin, the faker and libraries in build/lib, SPUs in build/lib/spu.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/static)
set(TESSERA_SPU_DIR ${CMAKE_BINARY_DIR}/lib/spu)

find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)
find_package(Threads REQUIRED)
find_package(X11 REQUIRED)

set(KHRONOS_GL_XML /usr/share/khronos-api/gl.xml CACHE FILEPATH "gl.xml of the Khronos registry")
set(KHRONOS_GLX_XML /usr/share/khronos-api/glx.xml CACHE FILEPATH "glx.xml of the Khronos registry")
if(NOT EXISTS ${KHRONOS_GL_XML})
  message(FATAL_ERROR "${KHRONOS_GL_XML} not found: install the Debian package khronos-api")
endif()

# The system libGL the passthrough SPU opens when CR_SYSTEM_GL_PATH is not set. Found by
# full path so the faker never opens itself by name.
find_file(TESSERA_SYSTEM_GL libGL.so.1 PATHS /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib
          NO_DEFAULT_PATH REQUIRED)

enable_testing()

add_subdirectory(common)
add_subdirectory(net)
add_subdirectory(dispatch)
add_subdirectory(packer)
add_subdirectory(unpacker)
add_subdirectory(spu)
add_subdirectory(config)
add_subdirectory(server)
add_subdirectory(tools)
add_subdirectory(launch)
add_subdirectory(scenegraph)
add_subdirectory(tests)
add_subdirectory(bench)

# `cmake --install build --prefix DIR`: the programs, the faker with its libGL directory and
# the SPU modules (found beside the programs, as DIR/lib/spu), and GL/tessera_cr.h, the
# header applications include for the GL_CR_* calls and tokens.
install(FILES sdk/include/GL/tessera_cr.h DESTINATION include/GL)
install(TARGETS crserver crreplay crlaunch crwall tessera-volren RUNTIME DESTINATION bin)
install(DIRECTORY ${CMAKE_BINARY_DIR}/lib/ DESTINATION lib USE_SOURCE_PERMISSIONS
        PATTERN static EXCLUDE PATTERN bench EXCLUDE)
