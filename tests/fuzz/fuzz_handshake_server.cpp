// The server side of the handshake (net/handshake.cpp): the bytes are what a client sends
// (HELLO, AUTH, ...). A bad peer gets REFUSED with a reason, never a crash. The challenge is
// random, so the fuzzer never passes AUTH: the WELCOME side is fuzz_handshake_client's.

#include <cstddef>
#include <cstdint>
#include <memory>

#include "fuzz_transport.h"
#include "tessera/net/connection.h"
#include "tessera/net/handshake.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tessera;
  net::Connection c(std::make_unique<fuzz::MemoryTransport>(data, size));
  net::ServerInfo info;
  info.vendor = "fuzz";
  info.extensions = "GL_ARB_multitexture";
  info.limits = {{0x0D33, 4096}};
  net::HandshakeOptions options;
  options.refusal_linger = std::chrono::milliseconds(0);
  (void)net::server_handshake(c, {}, info, options);
  // The payload codec on its own, with the bytes as one HELLO payload.
  (void)net::decode_hello({reinterpret_cast<const std::byte*>(data), size});
  return 0;
}
