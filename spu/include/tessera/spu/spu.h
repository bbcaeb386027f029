#pragma once

// The SPU interface. An SPU is a shared object in the SPU directory (build/lib/spu, or
// CR_SPU_DIR) named lib<name>spu.so that exports tessera_spu_descriptor(). The loader builds
// a chain back to front: each SPU receives the finished table of the SPU after it, copies it,
// and overrides the slots it implements; everything else falls through at no cost.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tessera/dispatch/command_info.h"
#include "tessera/dispatch/tables.h"
#include "tessera/spu/options.h"

namespace tessera {

// Bumped when this header changes incompatibly.
inline constexpr std::uint32_t kSpuAbi = 5;

// Traffic of one network connection since it was made, for SPUs that report it (perf).
// "raw" is before compression, "wire" what travelled; both include the 32-byte headers.
struct ConnectionCounters {
  std::string peer;  // the other end, as net names it ("tcp://127.0.0.1:7000")
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_received = 0;
  std::uint64_t bytes_sent_raw = 0;
  std::uint64_t bytes_sent_wire = 0;
  std::uint64_t bytes_received_raw = 0;
  std::uint64_t bytes_received_wire = 0;
  // crserver: how long the connection's stream was parked by the scheduler, waiting at
  // barriers, on semaphores and for the other clients' swaps (the program went on meanwhile).
  std::uint64_t parked_barrier_ns = 0;
  std::uint64_t parked_semaphore_ns = 0;
  std::uint64_t parked_swap_ns = 0;
};

// Services of the process an SPU runs in (the faker, crserver, or a test).
class SpuHost : public RealCallGuard {
 public:
  // Where messages of this process go and what it is called in them.
  virtual std::string process_name() const = 0;
  // crserver: the counters of the client connection whose stream this chain decodes. False
  // where a chain serves no connection (the faker, tests).
  virtual bool client_connection(ConnectionCounters* out) const {
    (void)out;
    return false;
  }
  // Tells chains of one process apart (crserver numbers its clients from 1); 0 elsewhere.
  virtual int chain_number() const { return 0; }
  // A chain loaded only to ask its SPUs something (crserver's start-up probe of the
  // renderer's strings): it should leave no output behind.
  virtual bool probe() const { return false; }
  // An SPU's stream to a server broke (the connection failed, the server dropped it as
  // malformed, or no reply came): what the program draws is lost, so its run has failed.
  // The faker makes the program's exit status say so; elsewhere it is only logged.
  virtual void stream_lost(const std::string& why) { (void)why; }
};

class Spu;

struct SpuArgs {
  const DispatchTable& next;  // the finished table of the next SPU in the chain
  const OptionValues& options;
  SpuHost& host;
  int position;  // 0 is the head of the chain
  // The SPUs after this one, nearest first, already created; they live as long as it does.
  std::span<const Spu* const> downstream = {};
};

class Spu {
 public:
  virtual ~Spu() = default;
  // The table this SPU presents to the one before it (or to the faker, at the head).
  DispatchTable table{};
  // Called at orderly shutdown, before the chain is destroyed.
  virtual void shutdown() {}
  // Appends the connections this SPU sends over (pack: its server), for perf.
  virtual void connections(std::vector<ConnectionCounters>* out) const { (void)out; }
  // The table the calling thread should use, for the head of a chain: an SPU that keeps
  // state per thread (pack's buffers) gives each thread its own; the default is `table`.
  virtual const DispatchTable* thread_table() { return &table; }
  // Whether the command in `slot` is refused here (it cannot travel; docs/commands.md). Asked
  // of the SPU itself: its refusals are its own module's code, unknown outside it.
  virtual bool refuses(std::size_t slot) const {
    (void)slot;
    return false;
  }
};

struct SpuDescriptor {
  std::uint32_t abi;
  std::uint64_t dispatch_abi;
  const char* name;
  const char* summary;
  // A terminal SPU handles every command itself (passthrough, null, pack); a chain must end
  // in one.
  bool terminal;
  const OptionSpec* options;
  std::size_t option_count;
  // Returns nullptr and sets *error when the SPU cannot start.
  std::unique_ptr<Spu> (*create)(const SpuArgs& args, std::string* error);
};

}  // namespace tessera

#define TESSERA_SPU_EXPORT(descriptor)                                            \
  extern "C" __attribute__((visibility("default"))) const tessera::SpuDescriptor* \
  tessera_spu_descriptor() {                                                      \
    return &(descriptor);                                                         \
  }
