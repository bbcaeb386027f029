#pragma once

// What the generated pack-SPU functions (build/generated/dispatch/pack_functions.cpp) need
// from the SPU: the packer, request ids, and round trips.

#include <cstdint>

#include "tessera/dispatch/command_info.h"
#include "tessera/packer/packer.h"

namespace tessera::pack {

using packer::ReplyReader;

class PackTarget {
 public:
  virtual ~PackTarget() = default;
  // Not behind a virtual call: every generated slot function goes through it.
  packer::Packer* packer_ = nullptr;
  packer::Packer& packer() { return *packer_; }
  virtual std::uint64_t next_request_id() = 0;
  // Flushes, waits for the reply to `id` and returns a reader over its results. Without a
  // server (a recording, null:) the reader is empty and every result reads as zero.
  virtual ReplyReader round_trip(std::uint64_t id, const char* command) = 0;
};

// Installs the generated functions of every generic command.
void install_generated(DispatchTable& table, PackTarget* target);

}  // namespace tessera::pack
