#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <thread>

#include "tessera/net/listener.h"
#include "test_util.h"

namespace tessera::net {
namespace {

using namespace std::chrono_literals;

Address addr(std::string_view text) {
  auto a = parse_address(text);
  EXPECT_TRUE(a) << a.error();
  return a ? *a : Address{};
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

TEST(Listener, TcpPortZeroAndAccept) {
  auto l = listen(addr("tcp://:0"));
  ASSERT_TRUE(l) << l.error();
  const Address& bound = (*l)->address();
  EXPECT_EQ(bound.host, "127.0.0.1");
  EXPECT_NE(bound.port, 0);
  auto client = connect(bound);
  ASSERT_TRUE(client) << client.error();
  auto server = (*l)->accept(5s);
  ASSERT_TRUE(server) << server.error();
  EXPECT_TRUE((*server)->peer().starts_with("tcp 127.0.0.1:")) << (*server)->peer();
  EXPECT_TRUE((*server)->is_local());
  EXPECT_EQ((*server)->kind(), TransportKind::kTcp);
  EXPECT_EQ((*client)->peer(), "tcp " + bound.to_string().substr(6));
  ASSERT_TRUE((*client)->send_text(MessageType::kHello, "hi").is_ok());
  Message m;
  ASSERT_TRUE((*server)->receive(m, 5s).is_ok());
  EXPECT_EQ(m.text(), "hi");
}

// crserver refuses to listen beyond loopback without a secret: this is how it knows.
TEST(Listener, SaysWhetherOnlyThisMachineCanConnect) {
  for (const char* local : {"tcp://127.0.0.1:0", "tcp://127.0.0.2:0", "tcp://localhost:0"}) {
    auto l = listen(addr(local));
    ASSERT_TRUE(l) << l.error();
    EXPECT_TRUE((*l)->loopback_only()) << local;
  }
  testing::TempDir dir;
  auto u = listen(addr("unix://" + dir.file("s")));
  ASSERT_TRUE(u) << u.error();
  EXPECT_TRUE((*u)->loopback_only());
  // Bound for a moment, never accepting: nothing is sent anywhere.
  auto any = listen(addr("tcp://0.0.0.0:0"));
  ASSERT_TRUE(any) << any.error();
  EXPECT_FALSE((*any)->loopback_only());
}

TEST(Listener, AcceptTimesOut) {
  auto l = listen(addr("tcp://127.0.0.1:0"));
  ASSERT_TRUE(l) << l.error();
  auto start = std::chrono::steady_clock::now();
  auto c = (*l)->accept(50ms);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.status().code(), Status::Code::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 45ms);
}

TEST(Listener, StopWakesABlockedAccept) {
  for (std::string_view kind : {"tcp", "unix"}) {
    testing::TempDir dir;
    auto l = listen(kind == "tcp" ? addr("tcp://127.0.0.1:0") : addr("unix://" + dir.file("s")));
    ASSERT_TRUE(l) << l.error();
    Status got;
    std::thread acceptor([&] {
      auto c = (*l)->accept();
      got = c.status();
    });
    std::this_thread::sleep_for(50ms);
    (*l)->stop();
    acceptor.join();
    EXPECT_EQ(got.code(), Status::Code::kClosed) << kind;
    EXPECT_EQ(got.message(), "listener stopped");
    // Stopped is for good, and a second stop is harmless.
    (*l)->stop();
    EXPECT_EQ((*l)->accept(0ms).status().code(), Status::Code::kClosed);
  }
}

TEST(Listener, UnixSocketFileLifecycle) {
  testing::TempDir dir;
  std::string path = dir.file("server.sock");
  {
    auto l = listen(addr("unix://" + path));
    ASSERT_TRUE(l) << l.error();
    EXPECT_TRUE(exists(path));
    // A second server on the same path is refused while the first answers.
    auto second = listen(addr("unix://" + path));
    ASSERT_FALSE(second);
    EXPECT_NE(second.error().find("another server is listening there"), std::string::npos);

    auto client = connect("unix://" + path);
    ASSERT_TRUE(client) << client.error();
    auto server = (*l)->accept(5s);
    ASSERT_TRUE(server) << server.error();
    EXPECT_EQ((*server)->kind(), TransportKind::kUnix);
    EXPECT_TRUE((*server)->peer().starts_with("unix " + path + " pid ")) << (*server)->peer();
    EXPECT_TRUE((*server)->is_local());
  }
  EXPECT_FALSE(exists(path));
}

TEST(Listener, UnixStaleSocketIsReplaced) {
  testing::TempDir dir;
  std::string path = dir.file("stale.sock");
  // A socket file whose server is gone: bound, never listened on, closed.
  int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un sun{};
  sun.sun_family = AF_UNIX;
  std::strcpy(sun.sun_path, path.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&sun), sizeof sun), 0);
  ::close(fd);
  ASSERT_TRUE(exists(path));
  auto l = listen(addr("unix://" + path));
  ASSERT_TRUE(l) << l.error();
  auto client = connect("unix://" + path);
  EXPECT_TRUE(client) << client.error();
}

TEST(Listener, RefusesWhatItCannotListenOn) {
  testing::TempDir dir;
  std::string path = dir.file("plain");
  std::ofstream(path) << "not a socket";
  auto l = listen(addr("unix://" + path));
  ASSERT_FALSE(l);
  EXPECT_NE(l.error().find("it exists and is not a socket"), std::string::npos);
  EXPECT_TRUE(exists(path));

  auto f = listen(addr("file:///tmp/x.tsr"));
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().find("only tcp:// and unix://"), std::string::npos);
  EXPECT_FALSE(listen(addr("null:")));

  auto taken = listen(addr("tcp://127.0.0.1:0"));
  ASSERT_TRUE(taken) << taken.error();
  auto again = listen((*taken)->address());
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().find("Address already in use"), std::string::npos) << again.error();
}

}  // namespace
}  // namespace tessera::net
