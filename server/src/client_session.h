#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "scheduler.h"
#include "tessera/dispatch_table.h"
#include "tessera/net/connection.h"

namespace tessera::server {

// One client: its connection, its decoder, and the stream the scheduler lets into the
// server's shared chain. A thread of its own keeps receiving while the stream is parked, so
// the program goes on sending (up to a bound) while other clients' streams run. A malformed
// stream ends this session only.
class ClientSession {
 public:
  // `memory_cap`: bytes the client's objects may take on the server (ClientMemory).
  ClientSession(std::unique_ptr<net::Connection> connection, Scheduler& scheduler,
                const DispatchTable& head, std::string name,
                std::uint64_t memory_cap = kDefaultMemoryCap);
  static constexpr std::uint64_t kDefaultMemoryCap = std::uint64_t{4096} << 20;
  // Decodes until the client says BYE, goes away, or sends something malformed. Returns
  // false when it ended on an error (already logged).
  bool run();
  void stop() { connection_->close(); }
  std::uint64_t commands() const { return commands_; }

 private:
  std::unique_ptr<net::Connection> connection_;
  Scheduler& scheduler_;
  const DispatchTable& head_;
  std::string name_;
  std::uint64_t memory_cap_;
  std::uint64_t commands_ = 0;
};

}  // namespace tessera::server
