#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tessera/net/handshake.h"
#include "tessera/spu/chain.h"

namespace tessera::server {

// What the server was told to run for each client: a server-side SPU chain (render last).
struct ChainConfig {
  std::vector<ChainEntry> entries;
  std::string spu_dir;
};

class ServerHost : public SpuHost {
 public:
  void enter() override {}
  void leave() override {}
  std::string process_name() const override { return "crserver"; }
};

// Loads one chain for one client.
std::unique_ptr<Chain> load_chain(const ChainConfig& config, ServerHost& host, std::string* error);

// Asks the chain's renderer for its strings and limits, through a throwaway context, for the
// handshake's WELCOME.
bool probe_server_info(const ChainConfig& config, net::ServerInfo* info, std::string* error);

}  // namespace tessera::server
