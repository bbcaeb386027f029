#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "server_chain.h"
#include "tessera/net/connection.h"

namespace tessera::server {

// One client: its connection, its own SPU chain (its contexts and windows are its own), and
// the loop that decodes its stream. A malformed stream ends this session only.
class ClientSession {
 public:
  ClientSession(std::unique_ptr<net::Connection> connection, const ChainConfig& config,
                std::string name);
  // Decodes until the client says BYE, goes away, or sends something malformed. Returns
  // false when it ended on an error (already logged).
  bool run();
  void stop() { connection_->close(); }
  std::uint64_t commands() const { return commands_; }

 private:
  std::unique_ptr<net::Connection> connection_;
  const ChainConfig& config_;
  std::string name_;
  std::uint64_t commands_ = 0;
};

}  // namespace tessera::server
