// tessera-soak: many short-lived clients of one crserver (integration.soak). Each connects,
// makes a context and a window, draws and swaps one frame, and vanishes in one of four ways:
// with BYE, by closing the socket, in the middle of a message (the header and part of the
// payload sent, then the socket closed), or parked at a barrier that no other client will
// reach. A server that keeps nothing of a client after it is gone ends the run with the
// memory and descriptors it had before.
//
//   tessera-soak --server tcp://HOST:PORT --clients N [--threads T] [--secret-file F]
//                [--ending bye|close|mid-message|mid-barrier]
//
// Without --ending the clients take the four endings in turn.
// Exits 0 when every client got through its handshake; a client refused or unable to connect
// is an error.

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "tessera/net/connection.h"
#include "tessera/net/handshake.h"
#include "tessera/packer/generated.h"
#include "tessera/packer/packer.h"

namespace {

using namespace tessera;

// Passes everything to the real transport, except that once `cut` is set the next write
// sends only its first `cut` bytes and then shuts the socket: a client that dies mid-message.
class CuttingTransport : public net::Transport {
 public:
  explicit CuttingTransport(std::unique_ptr<net::Transport> inner) : inner_(std::move(inner)) {}
  std::size_t cut = 0;

  net::TransportKind kind() const override { return inner_->kind(); }
  std::string peer() const override { return inner_->peer(); }
  bool is_local() const override { return inner_->is_local(); }
  net::Status write(std::span<const std::span<const std::byte>> parts) override {
    if (!cut) return inner_->write(parts);
    std::vector<std::byte> all;
    for (auto p : parts) all.insert(all.end(), p.begin(), p.end());
    std::span<const std::byte> head(all.data(), std::min(cut, all.size()));
    net::Status s = inner_->write(std::span(&head, 1));
    inner_->shutdown();
    return s;
  }
  net::Status read_some(std::span<std::byte> buffer, net::Deadline deadline,
                        std::size_t& got) override {
    return inner_->read_some(buffer, deadline, got);
  }
  void shutdown_write() override { inner_->shutdown_write(); }
  void shutdown() override { inner_->shutdown(); }

 private:
  std::unique_ptr<net::Transport> inner_;
};

class ConnectionSink : public packer::Sink {
 public:
  explicit ConnectionSink(net::Connection& c) : conn_(c) {}
  void send_commands(std::span<const std::span<const std::byte>> parts) override {
    (void)conn_.send(net::MessageType::kCommands, parts);
  }

 private:
  net::Connection& conn_;
};

enum class Ending { kBye, kClose, kMidMessage, kMidBarrier };

// One client's life; false when it could not connect or was refused.
bool one_client(const net::Address& where, std::span<const std::byte> secret, int index, int only,
                GLuint window, std::string* error) {
  auto transport = net::connect_transport(where, std::chrono::milliseconds(10000));
  if (!transport) {
    *error = transport.status().message();
    return false;
  }
  auto cutting = std::make_unique<CuttingTransport>(std::move(*transport));
  CuttingTransport* cut = cutting.get();
  net::Connection conn(std::move(cutting));
  auto info = net::client_handshake(conn, secret, "tessera-soak", false);
  if (!info) {
    *error = info.error();
    return false;
  }
  const Ending ending = Ending(only >= 0 ? only : index % 4);
  ConnectionSink sink(conn);
  packer::Packer p(sink, 64 << 10);
  const GLuint visual = 1 | 2;  // double-buffered, depth
  packer::pack_crCreateContext(p, 1, 0, visual, 2, 1, 0);
  packer::pack_crWindowCreate(p, window, visual, 64, 64);
  packer::pack_crMakeCurrent(p, window, window, 1);
  packer::pack_glClearColor(p, float(index % 7) / 7.0f, 0.5f, 0.25f, 1.0f);
  packer::pack_glClear(p, 0x4000 | 0x100);
  packer::pack_glBegin(p, 0x0004);  // GL_TRIANGLES
  packer::pack_glVertex2f(p, -1, -1);
  packer::pack_glVertex2f(p, 1, -1);
  packer::pack_glVertex2f(p, 0, 1);
  packer::pack_glEnd(p);
  if (ending == Ending::kMidMessage) {
    // The frame's commands are one message: only its header and the first part of its
    // payload arrive.
    cut->cut = net::kHeaderSize + 24;
    p.flush();
    return true;
  }
  packer::pack_crSwapBuffers(p, window, 0);
  if (ending == Ending::kMidBarrier) {
    // A barrier of two that nobody else reaches: the stream is parked there when it goes.
    const GLuint name = 0x50000 + GLuint(index);
    packer::pack_glBarrierCreateCR(p, name, 2);
    packer::pack_glBarrierExecCR(p, name);
  }
  p.flush();
  if (ending == Ending::kBye) {
    (void)conn.send(net::MessageType::kBye, std::span<const std::byte>());
    conn.close_gracefully();
  } else {
    conn.close();
  }
  return true;
}

[[noreturn]] void usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s --server tcp://HOST:PORT --clients N [--threads T] "
               "[--secret-file F] [--ending bye|close|mid-message|mid-barrier]\n",
               argv0);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string server, secret_file;
  long clients = 0;
  int threads = 4;
  int only = -1;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(argv[0]);
      return argv[++i];
    };
    if (a == "--server")
      server = value();
    else if (a == "--clients")
      clients = std::atol(value().c_str());
    else if (a == "--threads")
      threads = std::atoi(value().c_str());
    else if (a == "--secret-file")
      secret_file = value();
    else if (a == "--ending") {
      const std::string e = value();
      const char* names[] = {"bye", "close", "mid-message", "mid-barrier"};
      for (int k = 0; k < 4; ++k)
        if (e == names[k]) only = k;
      if (only < 0) usage(argv[0]);
    } else
      usage(argv[0]);
  }
  if (server.empty() || clients < 1 || threads < 1) usage(argv[0]);
  auto where = net::parse_address(server);
  if (!where) {
    std::fprintf(stderr, "tessera-soak: %s\n", where.status().message().c_str());
    return 2;
  }
  std::vector<std::byte> secret;
  if (!secret_file.empty()) {
    auto s = net::read_secret_file(secret_file);
    if (!s) {
      std::fprintf(stderr, "tessera-soak: %s\n", s.error().c_str());
      return 2;
    }
    secret = std::move(*s);
  }
  std::atomic<long> next{0}, failed{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      // Each thread's clients draw into a window of their own (ids far from a program's).
      const GLuint window = 1000 + GLuint(t);
      for (long i; (i = next.fetch_add(1)) < clients;) {
        std::string error;
        if (!one_client(*where, secret, int(i), only, window, &error)) {
          if (failed.fetch_add(1) < 5)
            std::fprintf(stderr, "tessera-soak: client %ld: %s\n", i, error.c_str());
        }
      }
    });
  }
  for (auto& t : pool) t.join();
  std::printf("tessera-soak: %ld clients, %ld failed\n", clients, failed.load());
  return failed.load() ? 1 : 0;
}
