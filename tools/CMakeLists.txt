add_subdirectory(imgcmp)
add_subdirectory(crwall)
add_subdirectory(crperf)
add_subdirectory(crcommands)
