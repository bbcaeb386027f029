# The configuration file model and parser (TOML, docs/config.md), used by crlaunch, crserver
# --config and crwall.
find_package(tomlplusplus REQUIRED)

add_library(tessera_config STATIC src/config.cpp)
target_include_directories(tessera_config PUBLIC include)
target_link_libraries(tessera_config PUBLIC tessera_spu PRIVATE tomlplusplus::tomlplusplus)
