#include "router.h"

#include "tessera/log.h"

namespace tessera::tilesort {

namespace {
// A server's buffer goes out when it reaches this; large enough that a frame of small
// commands is a few messages, small enough not to hold a server idle for long.
constexpr std::size_t kSendAt = 1 << 20;
}  // namespace

const char* traffic_name(Traffic t) {
  switch (t) {
    case Traffic::kState:
      return "state";
    case Traffic::kGeometry:
      return "geometry";
    case Traffic::kTexture:
      return "texture";
    case Traffic::kList:
      return "list";
    case Traffic::kBuffer:
      return "buffer";
    case Traffic::kCount:
      break;
  }
  return "?";
}

void Router::to_all(Traffic t) {
  dest_.assign(links_->size(), true);
  traffic_ = t;
}

void Router::to(const std::vector<bool>& servers, Traffic t) {
  dest_ = servers;
  traffic_ = t;
}

void Router::to_one(int server, Traffic t) {
  dest_.assign(links_->size(), false);
  dest_[std::size_t(server)] = true;
  traffic_ = t;
}

void Router::hold(std::vector<std::byte> bytes) {
  held_.insert(held_.end(), bytes.begin(), bytes.end());
}

void Router::place_held() {
  if (held_.empty()) return;
  std::vector<std::byte> held = take_held();
  for (std::size_t s = 0; s < links_->size(); ++s) append(int(s), held, Traffic::kState);
}

void Router::send_commands(std::span<const std::span<const std::byte>> parts) {
  place_held();  // issued before whatever comes now, a list being compiled included
  if (record_) {
    for (auto p : parts) record_->insert(record_->end(), p.begin(), p.end());
    return;
  }
  if (dest_.size() != links_->size()) dest_.assign(links_->size(), true);
  for (std::size_t s = 0; s < links_->size(); ++s)
    if (dest_[s]) put(int(s), parts);
}

void Router::append(int server, std::span<const std::byte> bytes, Traffic t) {
  place_held();
  ServerLink& l = (*links_)[std::size_t(server)];
  l.out.insert(l.out.end(), bytes.begin(), bytes.end());
  l.bytes[int(t)] += bytes.size();
  if (l.out.size() >= kSendAt) flush(server);
}

void Router::put(int server, std::span<const std::span<const std::byte>> parts) {
  ServerLink& l = (*links_)[std::size_t(server)];
  for (auto p : parts) {
    l.out.insert(l.out.end(), p.begin(), p.end());
    l.bytes[int(traffic_)] += p.size();
  }
  if (l.out.size() >= kSendAt) flush(server);
}

void Router::flush(int server) {
  place_held();
  ServerLink& l = (*links_)[std::size_t(server)];
  if (l.out.empty()) return;
  if (l.conn && !l.broken) {
    std::span<const std::byte> part(l.out);
    if (net::Status s = l.conn->send(net::MessageType::kCommands, std::span(&part, 1));
        !s.is_ok()) {
      l.broken = true;
      std::string why = "tilesort: server " + std::to_string(server) + " (" + l.address +
                        ") failed: " + s.message();
      log_error(why + "; its tiles get nothing more");
      if (host_) host_->stream_lost(why);
    }
  }
  l.out.clear();
}

void Router::flush_all() {
  for (std::size_t s = 0; s < links_->size(); ++s) flush(int(s));
}

}  // namespace tessera::tilesort
