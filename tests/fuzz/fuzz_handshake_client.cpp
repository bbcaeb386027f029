// The client side of the handshake (net/handshake.cpp): the bytes are what a server sends
// (CHALLENGE, then WELCOME or REFUSED). A hostile server makes the handshake fail with a
// reason; the program is never crashed by it.

#include <cstddef>
#include <cstdint>
#include <memory>

#include "fuzz_transport.h"
#include "tessera/net/connection.h"
#include "tessera/net/handshake.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tessera;
  net::Connection c(std::make_unique<fuzz::MemoryTransport>(data, size));
  (void)net::client_handshake(c, {}, "fuzz", size & 1);
  (void)net::decode_welcome({reinterpret_cast<const std::byte*>(data), size});
  return 0;
}
