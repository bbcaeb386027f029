# The wall image: the servers' tile images of one frame put together (crwall, crlaunch --out).
add_library(tessera_wall STATIC wall.cpp)
target_include_directories(tessera_wall PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_wall PUBLIC tessera_png tessera_config)

add_executable(crwall crwall.cpp)
target_link_libraries(crwall PRIVATE tessera_wall)
