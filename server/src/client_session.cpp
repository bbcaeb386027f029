#include "client_session.h"

#include "tessera/log.h"
#include "tessera/unpacker/pixel_decoders.h"
#include "tessera/unpacker/unpacker.h"

namespace tessera::server {
namespace {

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

}  // namespace

ClientSession::ClientSession(std::unique_ptr<net::Connection> connection, const ChainConfig& config,
                             std::string name)
    : connection_(std::move(connection)), config_(config), name_(std::move(name)) {}

bool ClientSession::run() {
  // Numbers the chains of this process for SPUs that name files after them (perf's
  // {instance}): clients in the order their chains start, from 1.
  static std::atomic<int> sessions{0};
  ServerHost host(connection_.get(), ++sessions);
  std::string error;
  std::unique_ptr<Chain> chain = load_chain(config_, host, &error);
  if (!chain) {
    log_error(name_ + ": cannot start the SPU chain: " + error);
    (void)connection_->close_with(net::MessageType::kError, error);
    return false;
  }
  unpacker::Unpacker unpacker;
  unpacker::register_pixel_decoders(unpacker);
  ConnectionReplies replies(*connection_);
  net::Message msg;
  bool ok = true;
  for (;;) {
    net::Status s = connection_->receive(msg);
    if (!s.is_ok()) {
      if (s.code() != net::Status::Code::kEndOfStream && s.code() != net::Status::Code::kClosed) {
        log_error(name_ + ": " + s.message());
        ok = false;
      }
      break;
    }
    if (msg.type == net::MessageType::kBye) break;
    if (msg.type != net::MessageType::kCommands) {
      error = "unexpected " + std::string(net::message_type_name(msg.type)) + " message";
      log_error(name_ + ": " + error + "; disconnecting it");
      (void)connection_->close_with(net::MessageType::kError, error);
      ok = false;
      break;
    }
    if (!unpacker.decode(msg.bytes(), chain->head(), replies, &error)) {
      log_error(name_ + ": malformed stream: " + error + "; disconnecting it");
      (void)connection_->close_with(net::MessageType::kError, error);
      ok = false;
      break;
    }
  }
  commands_ = unpacker.commands_decoded();
  log_info(name_ + ": done after " + std::to_string(commands_) + " commands");
  chain->shutdown();
  return ok;
}

}  // namespace tessera::server
