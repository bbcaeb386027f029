#include "client_session.h"

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "session_table.h"
#include "tessera/log.h"
#include "tessera/unpacker/pixel_decoders.h"
#include "tessera/unpacker/unpacker.h"

namespace tessera::server {
namespace {

// A parked stream's client may send this much before its sends wait for the server.
constexpr std::size_t kInboxBytes = std::size_t(64) << 20;

class ConnectionReplies : public unpacker::ReplySink {
 public:
  explicit ConnectionReplies(net::Connection& c) : c_(c) {}
  void send_reply(std::span<const std::byte> payload) override {
    if (net::Status s = c_.send(net::MessageType::kReply, payload); !s.is_ok())
      log_warn("reply not sent: " + s.message());
  }

 private:
  net::Connection& c_;
};

// Messages received and not yet decoded.
class Inbox {
 public:
  // The receiving thread: false once the decoder has given up.
  bool put(net::Message&& m) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return closed_ || bytes_ < kInboxBytes; });
    if (closed_) return false;
    bytes_ += m.payload.size();
    q_.push_back(std::move(m));
    cv_.notify_all();
    return true;
  }
  // The end of the stream: BYE (ok), or how receiving failed.
  void end(net::Status status) {
    std::lock_guard lock(mu_);
    ended_ = true;
    status_ = std::move(status);
    cv_.notify_all();
  }
  // The decoder: false at the end, with *status saying why.
  bool take(net::Message* m, net::Status* status) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return !q_.empty() || ended_; });
    if (q_.empty()) {
      *status = status_;
      return false;
    }
    *m = std::move(q_.front());
    q_.pop_front();
    bytes_ -= m->payload.size();
    cv_.notify_all();
    return true;
  }
  void close() {
    std::lock_guard lock(mu_);
    closed_ = true;
    cv_.notify_all();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<net::Message> q_;
  std::size_t bytes_ = 0;
  bool ended_ = false;
  bool closed_ = false;
  net::Status status_ = net::Status::ok();
};

}  // namespace

ClientSession::ClientSession(std::unique_ptr<net::Connection> connection, Scheduler& scheduler,
                             const DispatchTable& head, std::string name, std::uint64_t memory_cap)
    : connection_(std::move(connection)),
      scheduler_(scheduler),
      head_(head),
      name_(std::move(name)),
      memory_cap_(memory_cap) {}

bool ClientSession::run() {
  Stream stream(name_, connection_.get());
  scheduler_.join(stream);
  Inbox inbox;
  std::thread receiver([&] {
    net::Message m;
    for (;;) {
      net::Status s = connection_->receive(m);
      if (!s.is_ok()) {
        inbox.end(s);
        break;
      }
      if (m.type == net::MessageType::kBye) {
        inbox.end(net::Status::ok());
        break;
      }
      if (!inbox.put(std::move(m))) break;
      m = net::Message();
    }
    scheduler_.client_gone(stream);
  });

  unpacker::Unpacker unpacker;
  unpacker::register_pixel_decoders(unpacker);
  unpacker.stream_errors().memory_cap = memory_cap_;
  SessionTable table(scheduler_, stream, head_, &unpacker.stream_errors(), memory_cap_);
  ConnectionReplies replies(*connection_);
  net::Message msg;
  std::string error;
  bool ok = true, turn = false;
  for (;;) {
    net::Status s = net::Status::ok();
    if (!inbox.take(&msg, &s)) {
      if (!s.is_ok() && s.code() != net::Status::Code::kEndOfStream &&
          s.code() != net::Status::Code::kClosed) {
        log_error(name_ + ": " + s.message());
        ok = false;
      }
      break;
    }
    if (msg.type != net::MessageType::kCommands) {
      error = "unexpected " + std::string(net::message_type_name(msg.type)) + " message";
      log_error(name_ + ": " + error + "; disconnecting it");
      (void)connection_->close_with(net::MessageType::kError, error);
      ok = false;
      break;
    }
    if (!turn && !(turn = scheduler_.take_turn(stream))) break;  // the server is stopping
    bool decoded = unpacker.decode(msg.bytes(), table.table(), replies, &error);
    if (auto& notes = unpacker.stream_errors().messages; !notes.empty()) {
      // GL errors of the program's own making that GL did not raise itself (the program's
      // glGetError sees them), and calls left out to keep the server alive; the stream goes on.
      for (const std::string& note : notes) log_warn(name_ + ": " + note);
      notes.clear();
    }
    if (table.cancelled()) {
      turn = false;  // a cancelled wait gave the turn up and did not take it back
      log_warn(name_ + ": its stream was given up while it waited");
      break;
    }
    if (!decoded) {
      log_error(name_ + ": malformed stream: " + error + "; disconnecting it");
      (void)connection_->close_with(net::MessageType::kError, error);
      ok = false;
      break;
    }
    if (!table.keeps_turn()) {
      scheduler_.give_turn(stream);
      turn = false;
    }
  }
  if (!turn) scheduler_.take_final_turn(stream);
  table.end();
  scheduler_.leave(stream);
  scheduler_.give_turn(stream);
  inbox.close();
  connection_->close();
  receiver.join();
  commands_ = unpacker.commands_decoded();
  log_info(name_ + ": done after " + std::to_string(commands_) + " commands");
  return ok;
}

}  // namespace tessera::server
