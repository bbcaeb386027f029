# tessera_net: connections, transports, framing, handshake, compression and encryption
# (docs/wire-format.md, "Messages", "Handshake" and "Encryption").

# The shared libzstd: tessera_net also goes into SPU modules, and Debian's libzstd.a is not
# built to be linked into a shared object.
find_package(zstd CONFIG REQUIRED)
# libsodium: the handshake's SHA-256/HMAC, the channel's keys and XChaCha20-Poly1305. Debian
# ships no CMake package for it, only pkg-config's; its shared library, for the same reason
# as zstd's.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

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
target_link_libraries(tessera_net PUBLIC tessera_common PRIVATE zstd::libzstd_shared PkgConfig::SODIUM)
