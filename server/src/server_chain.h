#pragma once

#include <memory>
#include <string>
#include <vector>

#include "scheduler.h"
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
  // The server's chain, shared by every client: SPUs may ask for the clients' connection
  // counters (perf), summed over them, once the scheduler is known.
  explicit ServerHost(int number) : number_(number) {}
  void set_scheduler(const Scheduler* s) { scheduler_ = s; }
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
    if (probe_) return false;
    *out = scheduler_ ? scheduler_->connection_totals() : ConnectionCounters{"clients"};
    return true;
  }
  int chain_number() const override { return number_; }
  bool probe() const override { return probe_; }

 private:
  const Scheduler* scheduler_ = nullptr;
  int number_ = 0;
  bool probe_ = false;
};

// The server's one chain and the scheduler that lets the clients' streams into it.
class ServerCore {
 public:
  static std::unique_ptr<ServerCore> start(const ChainConfig& config, SchedulerOptions options,
                                           std::string* error);
  ~ServerCore() { shutdown(); }
  Scheduler& scheduler() { return *scheduler_; }
  const DispatchTable& head() const { return chain_->head(); }
  // Wakes every parked stream; then, once the sessions have ended, shuts the chain down.
  void stop() { scheduler_->stop(); }
  void shutdown();

 private:
  ServerCore() : host_(1) {}
  ServerHost host_;
  std::unique_ptr<Chain> chain_;
  std::unique_ptr<Scheduler> scheduler_;
  bool shut_down_ = false;
};

// Loads a chain.
std::unique_ptr<Chain> load_chain(const ChainConfig& config, ServerHost& host, std::string* error);

// Asks the chain's renderer for its strings and limits, through a throwaway context, for the
// handshake's WELCOME.
bool probe_server_info(const ChainConfig& config, net::ServerInfo* info, std::string* error);

}  // namespace tessera::server
