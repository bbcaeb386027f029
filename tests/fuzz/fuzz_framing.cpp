// Message framing (net/): the bytes a peer sends, read as messages until the stream ends or
// fails. Headers are validated, payloads read (split across reads) and zstd decoded; a
// failure must be a Status, never a crash, a hang or an allocation past the limit.

#include <cstddef>
#include <cstdint>
#include <memory>

#include "fuzz_transport.h"
#include "tessera/net/connection.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tessera;
  net::ConnectionOptions options;
  // Small enough that the fuzzer reaches it; what is checked is the same at any limit.
  options.max_message_length = 1 << 20;
  net::Connection c(std::make_unique<fuzz::MemoryTransport>(data, size), options);
  net::Message m;
  for (int i = 0; i < 1000; ++i) {
    if (!c.receive(m).is_ok()) break;
  }
  return 0;
}
