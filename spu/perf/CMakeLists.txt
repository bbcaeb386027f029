# The parts of perf that need no chain (categories, counters, rows), also used by its tests.
add_library(tessera_perf_core STATIC perf_core.cpp)
target_include_directories(tessera_perf_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_perf_core PUBLIC tessera_spu)

tessera_add_spu(perf perf_spu.cpp counting.cpp)
target_link_libraries(perfspu PRIVATE tessera_perf_core tessera_packer)
# One function template instantiated for ~3400 slots: quick to compile without -O2's inlining
# analysis, and counting is a handful of instructions either way.
set_source_files_properties(counting.cpp PROPERTIES COMPILE_OPTIONS "-O1;-g0")
add_dependencies(perfspu tessera_generated)
