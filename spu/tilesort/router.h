#pragma once

// Where encoded commands go. Tilesort has one packer; its output is routed by what the SPU
// says the commands are: state for every server, geometry for the servers whose tiles it
// touches, a retained object's definition into that object's record (sent later, to the
// servers that draw with it). Each server connection has its own buffer, sent when full and
// at sync points.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "tessera/net/connection.h"
#include "tessera/packer/packer.h"
#include "tessera/spu/spu.h"

namespace tessera::tilesort {

// What the routed bytes are, for the per-server counters.
enum class Traffic { kState, kGeometry, kTexture, kList, kBuffer, kCount };
const char* traffic_name(Traffic t);

struct ServerLink {
  std::string address;
  std::unique_ptr<net::Connection> conn;
  std::vector<std::byte> out;
  bool broken = false;
  std::uint64_t bytes[static_cast<int>(Traffic::kCount)] = {};
};

class Router : public packer::Sink {
 public:
  explicit Router(std::vector<ServerLink>* links) : links_(links) {}
  // Told when a server's connection fails (the program's run has then failed).
  void on_lost(SpuHost* host) { host_ = host; }

  // Where the next flushed commands go.
  void to_all(Traffic t = Traffic::kState);
  void to(const std::vector<bool>& servers, Traffic t);
  void to_one(int server, Traffic t);
  // Into a record (a display list, a texture's history) instead of any server.
  void record_into(std::vector<std::byte>* record) { record_ = record; }
  bool recording() const { return record_ != nullptr; }
  std::vector<std::byte>* recording_target() const { return record_; }

  void send_commands(std::span<const std::span<const std::byte>> parts) override;
  // Bytes that are already encoded commands (a record), to one server.
  void append(int server, std::span<const std::byte> bytes, Traffic t);
  // Sends what is buffered for one server, or for all.
  void flush(int server);
  void flush_all();

  // Commands for every server that can still be taken back: a context's queue that no flush
  // has sent, while it may yet be let go of without one (GLX_ARB_context_flush_control) or
  // give the next turn to another thread. Anything else routed or flushed sends them first.
  void hold(std::vector<std::byte> bytes);
  std::vector<std::byte> take_held() { return std::exchange(held_, {}); }

 private:
  void place_held();
  void put(int server, std::span<const std::span<const std::byte>> parts);
  std::vector<ServerLink>* links_;
  std::vector<bool> dest_;
  Traffic traffic_ = Traffic::kState;
  std::vector<std::byte>* record_ = nullptr;
  std::vector<std::byte> held_;
  SpuHost* host_ = nullptr;
};

}  // namespace tessera::tilesort
