add_subdirectory(imgcmp)
add_subdirectory(crwall)
add_subdirectory(crperf)
