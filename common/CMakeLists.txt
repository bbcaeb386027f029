add_library(tessera_common STATIC src/log.cpp src/text.cpp)
target_include_directories(tessera_common PUBLIC include)
target_link_libraries(tessera_common PUBLIC Threads::Threads)
