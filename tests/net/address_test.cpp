#include <gtest/gtest.h>

#include "tessera/net/address.h"

namespace tessera::net {
namespace {

Address parse_ok(std::string_view text) {
  auto a = parse_address(text);
  EXPECT_TRUE(a.is_ok()) << text << ": " << a.error();
  return a ? *a : Address{};
}

std::string parse_error(std::string_view text) {
  auto a = parse_address(text);
  EXPECT_FALSE(a.is_ok()) << text;
  return a ? std::string() : a.error();
}

TEST(Address, Tcp) {
  Address a = parse_ok("tcp://127.0.0.1:7000");
  EXPECT_EQ(a.kind, TransportKind::kTcp);
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 7000);
  EXPECT_EQ(a.to_string(), "tcp://127.0.0.1:7000");
  EXPECT_EQ(parse_ok("tcp://wall-node-3:65535").host, "wall-node-3");
  EXPECT_EQ(parse_ok("tcp://:0").host, "127.0.0.1");
  Address v6 = parse_ok("tcp://[::1]:7001");
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.to_string(), "tcp://[::1]:7001");
}

TEST(Address, PathKinds) {
  Address u = parse_ok("unix:///tmp/x.sock");
  EXPECT_EQ(u.kind, TransportKind::kUnix);
  EXPECT_EQ(u.path, "/tmp/x.sock");
  EXPECT_EQ(u.to_string(), "unix:///tmp/x.sock");
  Address f = parse_ok("file:///tmp/rec.tsr");
  EXPECT_EQ(f.kind, TransportKind::kFile);
  EXPECT_EQ(f.path, "/tmp/rec.tsr");
  EXPECT_EQ(parse_ok("null:").kind, TransportKind::kNull);
  EXPECT_EQ(parse_ok("null://").to_string(), "null:");
}

TEST(Address, Errors) {
  EXPECT_NE(parse_error("").find("empty"), std::string::npos);
  EXPECT_NE(parse_error("localhost:7000").find("unknown scheme \"localhost\""), std::string::npos);
  EXPECT_NE(parse_error("udp://1.2.3.4:5").find("unknown scheme \"udp\""), std::string::npos);
  EXPECT_NE(parse_error("127.0.0.1").find("no scheme"), std::string::npos);
  EXPECT_NE(parse_error("tcp:127.0.0.1:7000").find("must be followed by //"), std::string::npos);
  EXPECT_NE(parse_error("tcp://127.0.0.1").find("no port"), std::string::npos);
  EXPECT_NE(parse_error("tcp://127.0.0.1:").find("no port"), std::string::npos);
  EXPECT_NE(parse_error("tcp://127.0.0.1:70000").find("above 65535"), std::string::npos);
  EXPECT_NE(parse_error("tcp://127.0.0.1:7x").find("is not a number"), std::string::npos);
  EXPECT_NE(parse_error("tcp://127.0.0.1:-1").find("is not a number"), std::string::npos);
  EXPECT_NE(parse_error("tcp://::1:7000").find("in brackets"), std::string::npos);
  EXPECT_NE(parse_error("tcp://[::1:7000").find("without ']'"), std::string::npos);
  EXPECT_NE(parse_error("unix://x.sock").find("must be absolute"), std::string::npos);
  EXPECT_NE(parse_error("unix://").find("no path"), std::string::npos);
  EXPECT_NE(parse_error("file://rec.tsr").find("must be absolute"), std::string::npos);
  EXPECT_NE(parse_error("unix:///" + std::string(200, 'a')).find("at most 107 bytes"),
            std::string::npos);
  EXPECT_NE(parse_error("null:x").find("nothing after"), std::string::npos);
  // Every error shows the forms that would have worked.
  EXPECT_NE(parse_error("udp://x:1").find("tcp://HOST:PORT"), std::string::npos);
}

}  // namespace
}  // namespace tessera::net
