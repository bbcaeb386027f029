#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tessera/net/connection.h"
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
  ServerHost() = default;
  // A client's chain: SPUs may ask for its connection's counters (perf).
  ServerHost(const net::Connection* client, int number) : client_(client), number_(number) {}
  // The start-up probe's chain.
  static ServerHost probe_host() {
    ServerHost h;
    h.probe_ = true;
    return h;
  }

  void enter() override {}
  void leave() override {}
  std::string process_name() const override { return "crserver"; }
  bool client_connection(ConnectionCounters* out) const override {
    if (!client_) return false;
    net::ConnectionStats s = client_->stats();
    *out = {client_->peer(),   s.messages_sent,      s.messages_received,  s.bytes_sent_raw,
            s.bytes_sent_wire, s.bytes_received_raw, s.bytes_received_wire};
    return true;
  }
  int chain_number() const override { return number_; }
  bool probe() const override { return probe_; }

 private:
  const net::Connection* client_ = nullptr;
  int number_ = 0;
  bool probe_ = false;
};

// Loads one chain for one client.
std::unique_ptr<Chain> load_chain(const ChainConfig& config, ServerHost& host, std::string* error);

// Asks the chain's renderer for its strings and limits, through a throwaway context, for the
// handshake's WELCOME.
bool probe_server_info(const ChainConfig& config, net::ServerInfo* info, std::string* error);

}  // namespace tessera::server
