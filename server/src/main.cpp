// crserver: accepts clients, authenticates them, and renders their streams through the
// server's one SPU chain (render, by default), in the order its scheduler lets them in
// (scheduler.h: barriers, semaphores, combined swaps). Set with flags, or as one server of a
// configuration file (--config FILE --name NAME, docs/config.md); see `crserver --help`.

#include <malloc.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <list>
#include <mutex>
#include <string>
#include <thread>

#include "client_session.h"
#include "server_chain.h"
#include "tessera/config/config.h"
#include "tessera/log.h"
#include "tessera/net/address.h"
#include "tessera/net/handshake.h"
#include "tessera/net/listener.h"
#include "tessera/net/transport.h"
#include "tessera/text.h"

namespace tessera::server {
namespace {

const char* kUsage =
    "usage: crserver [--listen ADDR] [--chain SPUS] [--options OPTS] [--secret-file FILE]\n"
    "                [--insecure] [--spu-dir DIR] [--port-file FILE] [--clients N]\n"
    "                [--deadlock-timeout SECONDS] [--max-clients N] [--client-memory-mb MB]\n"
    "       crserver --replay FILE [--chain SPUS] [--options OPTS]\n"
    "       crserver --config FILE --name NAME [--out DIR] [--port-file FILE] [--spu-dir DIR]\n"
    "  --listen ADDR       tcp://HOST:PORT or unix:///PATH (default tcp://127.0.0.1:7000;\n"
    "                      port 0 lets the system choose, see --port-file)\n"
    "  --chain SPUS        server-side SPU chain, head first (default render)\n"
    "  --options OPTS      SPU options, spu.option=value;... (e.g.\n"
    "                      \"render.frame_dir=/tmp/frames;render.frame_every=1\")\n"
    "  --secret-file FILE  shared secret clients must prove they know (default: none);\n"
    "                      only its owner may read it (chmod 600). With it, clients that\n"
    "                      ask get an encrypted channel (docs/wire-format.md)\n"
    "  --insecure          allow listening beyond loopback (tcp://0.0.0.0, a host name)\n"
    "                      without --secret-file: any machine that reaches the port may\n"
    "                      draw. Without it such a server refuses to start\n"
    "  --port-file FILE    write the listening address here once accepting clients\n"
    "  --clients N         exit after N clients have come and gone (default: run until\n"
    "                      SIGINT/SIGTERM)\n"
    "  --deadlock-timeout SECONDS\n"
    "                      report streams that waited this long at a barrier, semaphore or\n"
    "                      combined swap, naming every client and what it waits on\n"
    "                      (default 30; 0: never; with --config the server's deadlock_timeout)\n"
    "  --max-clients N     clients served at once (default 256); one more is refused, with\n"
    "                      the reason, until one leaves (with --config: max_clients)\n"
    "  --client-memory-mb MB  what one client's textures, buffers and renderbuffers may take\n"
    "                      on this server (default 4096); past it a call is the client's\n"
    "                      GL_OUT_OF_MEMORY (with --config: client_memory_mb)\n"
    "  --replay FILE       decode a recorded stream (crreplay) instead of listening\n"
    "  --config FILE       run server NAME of a configuration file (docs/config.md): its\n"
    "                      address, chain, frames and the file's secret; a server whose\n"
    "                      transport is \"file\" replays its recording\n"
    "  --name NAME         which [[server]] of --config\n"
    "  --out DIR           with --config: the value of ${OUT}; frames default to DIR/frames\n";

struct Flags {
  std::string listen = "tcp://127.0.0.1:7000";
  std::string chain = "render";
  std::string options;
  std::string secret_file;
  std::string spu_dir;
  std::string port_file;
  std::string replay;
  std::string config;
  std::string name;
  std::string out;
  std::vector<std::string> given;  // flags given, to refuse those --config decides
  bool insecure = false;
  long clients = 0;
  long deadlock_timeout = 30;
  long max_clients = 256;
  long client_memory_mb = 4096;
};

bool parse_flags(int argc, char** argv, Flags* f) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "crserver: %s needs a value\n%s", a.c_str(), kUsage);
        return false;
      }
      *out = argv[++i];
      return true;
    };
    std::string n;
    f->given.push_back(a);
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--listen") {
      if (!value(&f->listen)) return false;
    } else if (a == "--chain") {
      if (!value(&f->chain)) return false;
    } else if (a == "--options") {
      if (!value(&f->options)) return false;
    } else if (a == "--secret-file") {
      if (!value(&f->secret_file)) return false;
    } else if (a == "--insecure") {
      f->insecure = true;
    } else if (a == "--spu-dir") {
      if (!value(&f->spu_dir)) return false;
    } else if (a == "--port-file") {
      if (!value(&f->port_file)) return false;
    } else if (a == "--replay") {
      if (!value(&f->replay)) return false;
    } else if (a == "--config") {
      if (!value(&f->config)) return false;
    } else if (a == "--name") {
      if (!value(&f->name)) return false;
    } else if (a == "--out") {
      if (!value(&f->out)) return false;
    } else if (a == "--max-clients") {
      std::string n;
      if (!value(&n)) return false;
      char* end = nullptr;
      f->max_clients = std::strtol(n.c_str(), &end, 10);
      if (n.empty() || *end || f->max_clients < 1 || f->max_clients > 4096) {
        std::fprintf(stderr, "crserver: --max-clients '%s' is not 1 to 4096\n", n.c_str());
        return false;
      }
    } else if (a == "--client-memory-mb") {
      if (!value(&n)) return false;
      char* end = nullptr;
      f->client_memory_mb = std::strtol(n.c_str(), &end, 10);
      if (n.empty() || *end || f->client_memory_mb < 1 || f->client_memory_mb > (1L << 24)) {
        std::fprintf(stderr, "crserver: --client-memory-mb '%s' is not 1 to 16777216\n", n.c_str());
        return false;
      }
    } else if (a == "--deadlock-timeout") {
      if (!value(&n)) return false;
      char* end = nullptr;
      f->deadlock_timeout = std::strtol(n.c_str(), &end, 10);
      if (n.empty() || *end || f->deadlock_timeout < 0 || f->deadlock_timeout > 86400) {
        std::fprintf(stderr, "crserver: --deadlock-timeout '%s' is not 0 to 86400 seconds\n",
                     n.c_str());
        return false;
      }
    } else if (a == "--clients") {
      if (!value(&n)) return false;
      char* end = nullptr;
      f->clients = std::strtol(n.c_str(), &end, 10);
      if (*end || f->clients < 0) {
        std::fprintf(stderr, "crserver: --clients '%s' is not a count\n", n.c_str());
        return false;
      }
    } else {
      std::fprintf(stderr, "crserver: unknown argument '%s'\n%s", a.c_str(), kUsage);
      return false;
    }
  }
  if (f->config.empty() && (!f->name.empty() || !f->out.empty())) {
    std::fprintf(stderr, "crserver: --name and --out go with --config\n%s", kUsage);
    return false;
  }
  return true;
}

// --config FILE --name NAME: the flags and chain of that server of the file.
bool apply_config(Flags* f, ChainConfig* chain) {
  for (const char* own :
       {"--listen", "--chain", "--options", "--secret-file", "--insecure", "--replay",
        "--deadlock-timeout", "--max-clients", "--client-memory-mb"}) {
    if (std::find(f->given.begin(), f->given.end(), own) != f->given.end()) {
      std::fprintf(stderr, "crserver: %s cannot be combined with --config (the file says it)\n",
                   own);
      return false;
    }
  }
  tessera::config::LoadOptions options;
  options.spu_dir = f->spu_dir;
  options.out_dir = f->out;
  tessera::config::Config c;
  std::string error;
  if (!tessera::config::load(f->config, options, &c, &error)) {
    std::fprintf(stderr, "crserver: %s\n", error.c_str());
    return false;
  }
  int i = f->name.empty() ? -1 : c.find_server(f->name);
  if (i < 0) {
    std::vector<std::string> names;
    for (const auto& s : c.servers) names.push_back(s.name);
    std::string list = names.empty() ? "none" : tessera::join(names, ", ");
    if (f->name.empty()) {
      std::fprintf(stderr, "crserver: --config needs --name (servers in %s: %s)\n",
                   f->config.c_str(), list.c_str());
    } else {
      std::fprintf(stderr, "crserver: %s has no server '%s' (its servers: %s)\n", f->config.c_str(),
                   f->name.c_str(), list.c_str());
    }
    return false;
  }
  const tessera::config::Server& s = c.servers[i];
  if (!c.global.log_level.empty()) setenv("CR_LOG_LEVEL", c.global.log_level.c_str(), 0);
  if (!s.display.empty()) setenv("DISPLAY", s.display.c_str(), 1);
  // How server-side SPUs (perf) label what they write.
  setenv("CR_SERVER_NAME", s.name.c_str(), 0);
  if (s.transport == tessera::config::Transport::kFile) {
    f->replay = s.path;
  } else {
    f->listen = s.listen_address();
  }
  f->secret_file = c.global.secret_file;
  f->insecure = c.global.insecure;
  f->deadlock_timeout = s.deadlock_timeout;
  f->max_clients = s.max_clients;
  f->client_memory_mb = s.client_memory_mb;
  chain->entries = s.chain;
  chain->spu_dir = c.global.spu_dir;
  return true;
}

SchedulerOptions scheduler_options(const Flags& f) {
  SchedulerOptions o;
  o.deadlock_timeout = std::chrono::seconds(f.deadlock_timeout);
  return o;
}

int replay(const Flags& f, const ChainConfig& config) {
  auto t = net::open_recording(f.replay);
  if (!t) {
    log_error("cannot replay '" + f.replay + "': " + t.status().message());
    return 1;
  }
  std::string error;
  std::unique_ptr<ServerCore> core = ServerCore::start(config, scheduler_options(f), &error);
  if (!core) {
    log_error("cannot start the SPU chain: " + error);
    return 1;
  }
  ClientSession session(std::make_unique<net::Connection>(std::move(t.value())), core->scheduler(),
                        core->head(), "replay " + f.replay);
  bool ok = session.run();
  core->shutdown();
  return ok ? 0 : 1;
}

std::atomic<net::Listener*> g_listener{nullptr};

void on_signal(int) {
  // Only async-signal-safe work here: stop() writes to the listener's wake-up pipe.
  if (net::Listener* l = g_listener.load()) l->stop();
}

int serve(const Flags& f, const ChainConfig& config) {
  std::vector<std::byte> secret;
  if (!f.secret_file.empty()) {
    auto s = net::read_secret_file(f.secret_file);
    if (!s) {
      log_error(s.status().message());
      return 1;
    }
    secret = std::move(s.value());
  }
  net::ServerInfo info;
  std::string error;
  if (!probe_server_info(config, &info, &error)) {
    log_error("cannot start: " + error);
    return 1;
  }
  auto addr = net::parse_address(f.listen);
  if (!addr) {
    log_error("--listen: " + addr.status().message());
    return 1;
  }
  auto listener = net::listen(addr.value());
  if (!listener) {
    log_error("cannot listen on " + f.listen + ": " + listener.status().message());
    return 1;
  }
  if (!listener.value()->loopback_only()) {
    // Reachable from other machines: without a secret, anyone who can reach the port could
    // draw on the wall, read frames back and use the server's memory and CPU.
    if (secret.empty() && !f.insecure) {
      log_error("refusing to listen on " + f.listen +
                " without a shared secret: other machines can reach it, and every one of them "
                "would be let in. Give --secret-file FILE (global.secret_file in a "
                "configuration), or --insecure (global.insecure = true) on a network you "
                "trust");
      return 1;
    }
    if (secret.empty()) {
      log_warn("listening on " + f.listen +
               " beyond loopback without a secret, as --insecure allows: any machine that "
               "reaches it may connect");
    }
  }
  g_listener = listener.value().get();
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
  std::string where = listener.value()->address().to_string();
  if (!f.port_file.empty()) {
    std::string tmp = f.port_file + ".tmp";
    std::ofstream(tmp) << where << "\n";
    std::rename(tmp.c_str(), f.port_file.c_str());
  }
  std::unique_ptr<ServerCore> core = ServerCore::start(config, scheduler_options(f), &error);
  if (!core) {
    log_error("cannot start the SPU chain: " + error);
    return 1;
  }
  log_info("crserver: " + info.renderer + ", listening on " + where);

  std::mutex mu;
  // Each client's thread, and whether it has ended: ended ones are joined as the server goes
  // on, so a server that has seen many clients come and go holds only the live ones' threads
  // (an unjoined thread keeps its stack and descriptor).
  struct ClientThread {
    std::thread thread;
    std::atomic<bool> ended{false};
  };
  std::list<ClientThread> threads;
  std::list<ClientSession*> live;
  std::atomic<long> finished{0};
  long accepted = 0;
  auto join_ended = [&] {
    for (auto it = threads.begin(); it != threads.end();) {
      if (!it->ended.load()) {
        ++it;
        continue;
      }
      it->thread.join();
      it = threads.erase(it);
    }
  };
  for (;;) {
    join_ended();
    if (f.clients && finished.load() >= f.clients) break;
    auto c = listener.value()->accept(std::chrono::milliseconds(200));
    if (!c) {
      if (c.status().code() == net::Status::Code::kTimeout) continue;
      if (c.status().code() == net::Status::Code::kClosed) break;
      log_warn("accept: " + c.status().message());
      continue;
    }
    std::unique_ptr<net::Connection> conn = std::move(c.value());
    if (f.clients && accepted >= f.clients) {
      (void)conn->close_with(net::MessageType::kRefused, "this server takes no more clients");
      continue;
    }
    // Each client costs two threads, a descriptor and its inbox: beyond the limit one more is
    // told so, and the others are not slowed by it.
    if (long(threads.size()) >= f.max_clients) {
      log_warn("refusing " + conn->peer() + ": " + std::to_string(threads.size()) +
               " clients are connected, the server's max_clients");
      (void)conn->close_with(net::MessageType::kRefused,
                             "the server serves " + std::to_string(f.max_clients) +
                                 " clients at most (max_clients), and has as many; try again "
                                 "when one has left",
                             std::chrono::milliseconds(50));
      continue;
    }
    ++accepted;
    std::string name = "client " + std::to_string(accepted) + " (" + conn->peer() + ")";
    ClientThread& slot = threads.emplace_back();
    slot.thread = std::thread([&, &ended = slot.ended, conn = std::move(conn), name]() mutable {
      auto hello = net::server_handshake(*conn, secret, info);
      if (!hello) {
        log_warn(name + ": handshake failed: " + hello.status().message());
      } else {
        ClientSession session(std::move(conn), core->scheduler(), core->head(),
                              name + " '" + hello.value().name + "'" +
                                  (hello.value().encryption ? " (encrypted)" : ""),
                              static_cast<std::uint64_t>(f.client_memory_mb) << 20);
        {
          std::lock_guard lock(mu);
          live.push_back(&session);
        }
        session.run();
        std::lock_guard lock(mu);
        live.remove(&session);
      }
      // What the client's stream, decoder and connection took is free now; give it back to
      // the system, or a server that many clients came and went from keeps its high water
      // (malloc's per-thread arenas hold freed memory).
      malloc_trim(0);
      ++finished;
      ended.store(true);
    });
  }
  listener.value()->stop();
  {
    std::lock_guard lock(mu);
    for (ClientSession* s : live) s->stop();
  }
  core->stop();  // streams parked at a barrier or semaphore give up
  for (ClientThread& t : threads) t.thread.join();
  core->shutdown();
  g_listener = nullptr;
  return 0;
}

}  // namespace
}  // namespace tessera::server

int main(int argc, char** argv) {
  using namespace tessera::server;
  Flags f;
  if (!parse_flags(argc, argv, &f)) return 2;
  ChainConfig config;
  if (!f.config.empty()) {
    if (!apply_config(&f, &config)) return 2;
    return f.replay.empty() ? serve(f, config) : replay(f, config);
  }
  config.spu_dir = f.spu_dir.empty() ? tessera::default_spu_dir() : f.spu_dir;
  std::string error;
  if (!tessera::parse_chain_spec(f.chain, f.options, &config.entries, &error)) {
    tessera::log_error(error);
    return 2;
  }
  return f.replay.empty() ? serve(f, config) : replay(f, config);
}
