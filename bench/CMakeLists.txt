# Benchmarks. Built with everything else into build/bin, run by bench/run.sh, never by ctest:
# tests do not assert on timings.

# A MODULE, like an SPU: it is only ever dlopen'd, never linked.
add_library(bench_baseline MODULE baseline_lib.cpp)
set_target_properties(bench_baseline PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                                ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/bench)

add_executable(bench_faker_call bench_faker_call.cpp)
target_link_libraries(bench_faker_call PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(bench_faker_call bench_baseline)
# The faker is dlopen'd, not linked, so the benchmark runs against whatever the build made;
# the dependency is only there so building the benchmark builds what it measures.
if(TARGET crfaker)
  set(bench_faker_path $<TARGET_FILE:crfaker>)
  add_dependencies(bench_faker_call crfaker)
else()
  set(bench_faker_path ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/libcrfaker.so)
endif()
if(TARGET nullspu)
  add_dependencies(bench_faker_call nullspu)
endif()
target_compile_definitions(bench_faker_call PRIVATE
  TESSERA_FAKER_PATH="${bench_faker_path}"
  TESSERA_BASELINE_PATH="$<TARGET_FILE:bench_baseline>")

# The stream: pack -> loopback tcp -> crserver (null chain), against raw loopback TCP; with
# --encrypt also against raw TCP sealed with libsodium's XChaCha20-Poly1305.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
add_executable(bench_stream bench_stream.cpp)
target_link_libraries(bench_stream PRIVATE ${CMAKE_DL_LIBS} Threads::Threads PkgConfig::SODIUM)
add_dependencies(bench_stream crfaker packspu nullspu crserver)
target_compile_definitions(bench_stream PRIVATE
  TESSERA_FAKER_PATH="$<TARGET_FILE:crfaker>"
  TESSERA_CRSERVER_PATH="$<TARGET_FILE:crserver>")

# Tilesort's thread turns around a call, against the bare call.
add_executable(bench_thread_turns bench_thread_turns.cpp ${CMAKE_SOURCE_DIR}/spu/tilesort/thread_turns.cpp)
target_include_directories(bench_thread_turns PRIVATE ${CMAKE_SOURCE_DIR}/spu/tilesort)
target_link_libraries(bench_thread_turns PRIVATE tessera_spu Threads::Threads)
