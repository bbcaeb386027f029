#pragma once

// The SPU interface. An SPU is a shared object in the SPU directory (build/lib/spu, or
// CR_SPU_DIR) named lib<name>spu.so that exports tessera_spu_descriptor(). The loader builds
// a chain back to front: each SPU receives the finished table of the SPU after it, copies it,
// and overrides the slots it implements; everything else falls through at no cost.

#include <cstdint>
#include <memory>
#include <string>

#include "tessera/dispatch/command_info.h"
#include "tessera/dispatch/tables.h"
#include "tessera/spu/options.h"

namespace tessera {

// Bumped when this header changes incompatibly.
inline constexpr std::uint32_t kSpuAbi = 1;

// Services of the process an SPU runs in (the faker, crserver, or a test).
class SpuHost : public RealCallGuard {
 public:
  // Where messages of this process go and what it is called in them.
  virtual std::string process_name() const = 0;
};

struct SpuArgs {
  const DispatchTable& next;  // the finished table of the next SPU in the chain
  const OptionValues& options;
  SpuHost& host;
  int position;  // 0 is the head of the chain
};

class Spu {
 public:
  virtual ~Spu() = default;
  // The table this SPU presents to the one before it (or to the faker, at the head).
  DispatchTable table{};
  // Called at orderly shutdown, before the chain is destroyed.
  virtual void shutdown() {}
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
