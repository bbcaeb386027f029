# crlaunch: a configuration's servers, then the program under the faker (docs/config.md).
add_executable(crlaunch crlaunch.cpp)
target_link_libraries(crlaunch PRIVATE tessera_config tessera_wall)
# It starts these; a build of crlaunch alone should give it what it runs.
add_dependencies(crlaunch crserver crfaker)
