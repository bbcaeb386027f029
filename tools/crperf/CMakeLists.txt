# crperf is a Python script (standard library only); build/bin/crperf is a copy that runs it.
configure_file(crperf.py ${CMAKE_BINARY_DIR}/bin/crperf COPYONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                WORLD_READ WORLD_EXECUTE)
