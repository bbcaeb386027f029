# What the application side does with every GL command (docs/commands.md is made from it).
add_executable(crcommands crcommands.cpp)
target_link_libraries(crcommands PRIVATE tessera_spu)
add_dependencies(crcommands packspu)
