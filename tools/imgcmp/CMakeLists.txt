find_package(PNG REQUIRED)

# PNG reading and writing for every tool and test program that handles pictures.
add_library(tessera_png STATIC png_io.cpp)
target_include_directories(tessera_png PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_png PUBLIC PNG::PNG)

add_executable(crimgcmp crimgcmp.cpp)
target_link_libraries(crimgcmp PRIVATE tessera_png)
