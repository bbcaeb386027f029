# tessera_net: connections, transports, framing, handshake and compression
# (docs/wire-format.md, "Messages" and "Handshake").

# The shared libzstd: tessera_net also goes into SPU modules, and Debian's libzstd.a is not
# built to be linked into a shared object.
find_package(zstd CONFIG REQUIRED)

add_library(tessera_net STATIC
  src/address.cpp
  src/buffer.cpp
  src/connection.cpp
  src/crypto.cpp
  src/file_transport.cpp
  src/handshake.cpp
  src/listener.cpp
  src/message.cpp
  src/socket_transport.cpp)
target_include_directories(tessera_net PUBLIC include)
target_link_libraries(tessera_net PUBLIC tessera_common PRIVATE zstd::libzstd_shared)
