// crreplay: plays a recorded stream (pack.server=file://...) either into a running crserver
// (--server ADDR: the recording's COMMANDS go out as they were recorded, the server's replies
// are read and dropped) or into a local server-side chain (default render; --options
// "render.frame_dir=DIR" writes its frames), through the same decoder crserver uses.

#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include "client_session.h"
#include "server_chain.h"
#include "tessera/log.h"
#include "tessera/net/connection.h"
#include "tessera/net/handshake.h"

namespace {

const char* kUsage =
    "usage: crreplay FILE [--server ADDR [--secret-file F]] [--chain SPUS] [--options OPTS]\n"
    "  --server ADDR   play into a running crserver (tcp://HOST:PORT, unix:///PATH)\n"
    "  --chain SPUS    local server-side chain when no --server (default render)\n"
    "  --options OPTS  its SPU options, e.g. \"render.frame_dir=/tmp/frames\"\n";

int into_server(const std::string& file, const std::string& where, const std::string& secret_file) {
  using namespace tessera;
  auto rec = net::open_replay(file);
  if (!rec) {
    log_error("cannot replay '" + file + "': " + rec.status().message());
    return 1;
  }
  auto conn = net::connect(where);
  if (!conn) {
    log_error("cannot reach '" + where + "': " + conn.status().message());
    return 1;
  }
  std::vector<std::byte> secret;
  if (!secret_file.empty()) {
    auto s = net::read_secret_file(secret_file);
    if (!s) {
      log_error(s.status().message());
      return 1;
    }
    secret = std::move(s.value());
  }
  // As pack's encrypt=auto: the channel is encrypted to another machine when there is a
  // secret to make its keys from.
  net::HandshakeOptions options;
  options.encrypt = !conn.value()->is_local() && !secret.empty();
  auto hello = net::client_handshake(*conn.value(), secret, "crreplay", false, options);
  if (!hello) {
    log_error("handshake with '" + where + "' failed: " + hello.status().message());
    return 1;
  }
  // Replies to the recording's round trips still come; nobody waits for them.
  net::Connection& server = *conn.value();
  std::thread drain([&server] {
    net::Message m;
    // The server closes after our BYE; the timeout only bounds a server that never does.
    while (server.receive(m, std::chrono::milliseconds(10000)).is_ok()) {
      if (m.type == net::MessageType::kError)
        log_error("the server reported: " + std::string(m.text()));
    }
  });
  net::Message msg;
  long sent = 0;
  int rc = 0;
  for (;;) {
    net::Status s = rec.value()->receive(msg);
    if (!s.is_ok()) {
      if (s.code() != net::Status::Code::kEndOfStream) {
        log_error("reading '" + file + "': " + s.message());
        rc = 1;
      }
      break;
    }
    if (msg.type != net::MessageType::kCommands) continue;
    if (!server.send(net::MessageType::kCommands, msg.bytes()).is_ok()) {
      rc = 1;
      break;
    }
    ++sent;
  }
  (void)server.send(net::MessageType::kBye, std::span<const std::byte>());
  drain.join();
  server.close();
  log_info("crreplay: " + std::to_string(sent) + " command buffers sent to " + where);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tessera;
  std::string file, server, secret_file, chain = "render", options;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "crreplay: %s needs a value\n%s", a.c_str(), kUsage);
        std::exit(2);
      }
      *out = argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--server") {
      value(&server);
    } else if (a == "--secret-file") {
      value(&secret_file);
    } else if (a == "--chain") {
      value(&chain);
    } else if (a == "--options") {
      value(&options);
    } else if (!a.empty() && a[0] != '-' && file.empty()) {
      file = a;
    } else {
      std::fprintf(stderr, "crreplay: unknown argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (file.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  if (!server.empty()) return into_server(file, server, secret_file);
  server::ChainConfig config;
  config.spu_dir = default_spu_dir();
  std::string error;
  if (!parse_chain_spec(chain, options, &config.entries, &error)) {
    log_error(error);
    return 2;
  }
  auto rec = net::open_replay(file);
  if (!rec) {
    log_error("cannot replay '" + file + "': " + rec.status().message());
    return 1;
  }
  std::unique_ptr<server::ServerCore> core =
      server::ServerCore::start(config, server::SchedulerOptions{}, &error);
  if (!core) {
    log_error("cannot start the SPU chain: " + error);
    return 1;
  }
  server::ClientSession session(std::move(rec.value()), core->scheduler(), core->head(),
                                "replay " + file);
  bool ok = session.run();
  core->shutdown();
  return ok ? 0 : 1;
}
