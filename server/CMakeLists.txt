add_executable(crserver src/main.cpp src/client_session.cpp src/server_chain.cpp
               src/scheduler.cpp src/session_table.cpp src/client_memory.cpp)
target_link_libraries(crserver PRIVATE tessera_unpacker tessera_spu tessera_config tessera_net Threads::Threads)
add_dependencies(crserver renderspu)

# crreplay: a recorded stream into a running server or a local chain.
add_executable(crreplay src/crreplay.cpp src/client_session.cpp src/server_chain.cpp
               src/scheduler.cpp src/session_table.cpp src/client_memory.cpp)
target_link_libraries(crreplay PRIVATE tessera_unpacker tessera_spu tessera_net Threads::Threads)
add_dependencies(crreplay renderspu)
