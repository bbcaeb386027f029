add_subdirectory(unit)
add_subdirectory(codec)
add_subdirectory(programs)
add_subdirectory(integration)
