# libFuzzer targets (TESSERA_FUZZ=ON, clang): one per attack surface, each with a seed corpus
# in corpus/<target>/. bench/fuzz.sh builds and runs them for as long as asked; the
# fuzz-smoke tests run each for a fixed number of inputs:
#   ctest --test-dir build-fuzz -L fuzz-smoke
set(TESSERA_FUZZ_SMOKE_RUNS 2000 CACHE STRING "inputs each fuzz-smoke test runs")

# tessera_fuzz_target(NAME SOURCE LIBS...): the target and its fuzz-smoke test, which
# starts from corpus/NAME and writes what it finds into a scratch directory of the build.
function(tessera_fuzz_target name source)
  add_executable(${name} ${source})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/smoke/${name})
  add_test(NAME fuzz-smoke.${name}
           COMMAND sh -c "rm -rf '${work}' && mkdir -p '${work}' && exec \"$0\" -runs=${TESSERA_FUZZ_SMOKE_RUNS} -seed=1 -max_len=65536 -timeout=60 '${work}' '${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}'"
                   $<TARGET_FILE:${name}>)
  set_tests_properties(fuzz-smoke.${name} PROPERTIES LABELS fuzz-smoke TIMEOUT 600
                       ENVIRONMENT "CR_LOG_LEVEL=error;ASAN_OPTIONS=detect_leaks=0")
endfunction()

tessera_fuzz_target(fuzz_framing fuzz_framing.cpp tessera_net)
tessera_fuzz_target(fuzz_handshake_server fuzz_handshake_server.cpp tessera_net)
tessera_fuzz_target(fuzz_handshake_client fuzz_handshake_client.cpp tessera_net)
tessera_fuzz_target(fuzz_config fuzz_config.cpp tessera_config)
tessera_fuzz_target(fuzz_replies fuzz_replies.cpp tessera_pack_client)

# The decoder through the server's session table into a real chain: render (OSMesa) or null.
foreach(chain render null)
  set(t fuzz_unpacker_${chain})
  tessera_fuzz_target(${t} fuzz_unpacker.cpp tessera_unpacker tessera_spu tessera_net
                      Threads::Threads)
  target_sources(${t} PRIVATE ${CMAKE_SOURCE_DIR}/server/src/scheduler.cpp
                              ${CMAKE_SOURCE_DIR}/server/src/session_table.cpp
                              ${CMAKE_SOURCE_DIR}/server/src/client_memory.cpp)
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/server/src)
  target_compile_definitions(${t} PRIVATE TESSERA_FUZZ_CHAIN="${chain}"
                                          TESSERA_FUZZ_SPU_DIR="${TESSERA_SPU_DIR}")
  add_dependencies(${t} ${chain}spu)
endforeach()
