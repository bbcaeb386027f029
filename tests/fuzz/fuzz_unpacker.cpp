// The decoder over every opcode, as a server runs it: one COMMANDS payload from a client,
// decoded through the server's session table (context and window ids, barriers, swaps) into
// a real chain, the render SPU (OSMesa, no frames written) or the null SPU
// (TESSERA_FUZZ_CHAIN). Each input gets a fresh client: a context and a 64x64 window made
// current first, everything the client made destroyed after, so no GL state carries over
// from one input to the next. A bad command must end the decode with a reason; GL errors
// are GL's.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "scheduler.h"
#include "session_table.h"
#include "tessera/packer/generated.h"
#include "tessera/packer/packer.h"
#include "tessera/spu/chain.h"
#include "tessera/unpacker/pixel_decoders.h"
#include "tessera/unpacker/unpacker.h"

namespace {

using namespace tessera;

// Low, so that the decoder's outputs stay small: a glSelectBuffer of a fuzzed size made the
// target spend 84% of its time zeroing and replying with buffers of up to 256 MiB.
constexpr std::uint64_t kMemoryCap = std::uint64_t{16} << 20;

class FuzzHost final : public SpuHost {
 public:
  void enter() override {}
  void leave() override {}
  std::string process_name() const override { return "crserver"; }
  bool client_connection(ConnectionCounters*) const override { return false; }
  int chain_number() const override { return 1; }
  bool probe() const override { return false; }
};

class Replies final : public unpacker::ReplySink {
 public:
  void send_reply(std::span<const std::byte> payload) override { bytes += payload.size(); }
  std::size_t bytes = 0;
};

class Collect final : public packer::Sink {
 public:
  void send_commands(std::span<const std::span<const std::byte>> parts) override {
    for (auto p : parts) bytes.insert(bytes.end(), p.begin(), p.end());
  }
  std::vector<std::byte> bytes;
};

struct Server {
  FuzzHost host;
  std::unique_ptr<Chain> chain;
  std::unique_ptr<server::Scheduler> scheduler;
  std::vector<std::byte> setup;  // the client's first message: context, window, current
};

Server* start() {
  auto* s = new Server;
  std::string error;
  s->chain = Chain::load({{TESSERA_FUZZ_CHAIN, {}}}, TESSERA_FUZZ_SPU_DIR, s->host, &error);
  if (!s->chain) {
    std::fprintf(stderr, "fuzz_unpacker: %s\n", error.c_str());
    std::abort();
  }
  server::SchedulerOptions options;
  options.deadlock_timeout = std::chrono::milliseconds(50);
  s->scheduler = std::make_unique<server::Scheduler>(s->chain->head(), s->chain->head(), options);
  Collect c;
  {
    packer::Packer pk(c);
    packer::pack_crCreateContext(pk, 1, 0, 1 | 2 | 4 | 8, 2, 1, 0);
    packer::pack_crWindowCreate(pk, 1, 1 | 2 | 4 | 8, 64, 64);
    packer::pack_crMakeCurrent(pk, 1, 1, 1);
    pk.flush();
  }
  s->setup = std::move(c.bytes);
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Leaked on purpose: the chain's threads may still run at exit.
  static Server* s = start();
  static unpacker::Unpacker* u = [] {
    auto* u = new unpacker::Unpacker;
    unpacker::register_pixel_decoders(*u);
    return u;
  }();
  // Commands are 8-aligned in a payload, and so in the buffer the decoder reads.
  std::vector<std::uint64_t> aligned((size + 7) / 8);
  if (size) std::memcpy(aligned.data(), data, size);
  std::span<const std::byte> payload(reinterpret_cast<const std::byte*>(aligned.data()), size);

  // As ClientSession does, with a client that has gone already: a barrier or semaphore
  // nobody else will reach gives the stream up (after the deadlock timeout) instead of
  // waiting for ever.
  server::Stream stream("fuzz", nullptr);
  s->scheduler->join(stream);
  s->scheduler->client_gone(stream);
  bool turn = s->scheduler->take_turn(stream);
  {
    Replies replies;
    // A fresh client's decoder state, and a cap low enough that no input takes the target
    // past libFuzzer's memory limit (2 GB, with ASan's shadow).
    u->stream_errors() = {};
    u->stream_errors().memory_cap = kMemoryCap;
    server::SessionTable table(*s->scheduler, stream, s->chain->head(), &u->stream_errors(),
                               kMemoryCap);
    std::string error;
    if (turn && u->decode(s->setup, table.table(), replies, &error) && !table.cancelled())
      (void)u->decode(payload, table.table(), replies, &error);
    if (table.cancelled() || !turn) s->scheduler->take_final_turn(stream);
    table.end();
    s->scheduler->leave(stream);
    s->scheduler->give_turn(stream);
  }
  return 0;
}
