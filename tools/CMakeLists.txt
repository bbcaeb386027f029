add_subdirectory(imgcmp)
