// The encrypted channel (docs/wire-format.md, "Encryption"): first Connection with keys given
// by hand, then the whole handshake.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <thread>
#include <vector>

#include "tessera/net/crypto.h"
#include "tessera/net/handshake.h"
#include "tessera/net/listener.h"
#include "test_util.h"

namespace tessera::net {
namespace {

using namespace std::chrono_literals;
using testing::bytes_of;

ChannelKey key_of(std::uint32_t seed) {
  ChannelKey k;
  auto r = testing::random_payload(k.size(), seed);
  std::copy(r.begin(), r.end(), k.begin());
  return k;
}

bool same_bytes(std::span<const std::byte> a, std::span<const std::byte> b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size()) == 0);
}

// A sends to B through the test's hands: what A writes is read whole from `tap`, and what
// the test writes into `feed` is what B receives.
struct Tapped {
  std::unique_ptr<Connection> a, b;
  std::unique_ptr<Transport> tap, feed;

  Tapped() {
    auto one = transport_pair();
    auto two = transport_pair();
    EXPECT_TRUE(one.is_ok() && two.is_ok());
    a = std::make_unique<Connection>(std::move(one->first));
    tap = std::move(one->second);
    feed = std::move(two->first);
    b = std::make_unique<Connection>(std::move(two->second));
    a->enable_encryption(key_of(1), key_of(2));
    b->enable_encryption(key_of(2), key_of(1));
  }

  // One whole message as A wrote it.
  std::vector<std::byte> take() {
    std::vector<std::byte> bytes(kHeaderSize);
    read_exactly(bytes);
    MessageHeader h = decode_header(std::span<const std::byte, kHeaderSize>(bytes.data(), 32));
    bytes.resize(kHeaderSize + h.length);
    read_exactly(std::span(bytes).subspan(kHeaderSize));
    return bytes;
  }
  void read_exactly(std::span<std::byte> out) {
    std::size_t done = 0;
    while (done < out.size()) {
      std::size_t got = 0;
      Status s = tap->read_some(out.subspan(done), Clock::now() + 5s, got);
      ASSERT_TRUE(s.is_ok()) << s.message();
      done += got;
    }
  }
  void give(std::span<const std::byte> bytes) {
    ASSERT_TRUE(feed->write(std::span(&bytes, 1)).is_ok());
  }
};

TEST(Encryption, EveryKindOfMessageRoundTrips) {
  auto pair = connection_pair();
  ASSERT_TRUE(pair) << pair.error();
  auto& [a, b] = *pair;
  a->enable_encryption(key_of(1), key_of(2));
  b->enable_encryption(key_of(2), key_of(1));
  EXPECT_TRUE(a->encryption());
  a->set_compression(true);

  auto text = bytes_of("glBegin");
  auto large = testing::random_payload(9 << 20, 3);          // incompressible: sent as is
  auto compressible = testing::repetitive_payload(1 << 20);  // compressed, then encrypted
  std::vector<std::vector<std::byte>> pieces;
  std::vector<std::span<const std::byte>> parts;
  for (int i = 0; i < 40; ++i) {
    pieces.push_back(testing::random_payload(static_cast<std::size_t>((i * 53) % 500), i));
  }
  for (auto& p : pieces) parts.push_back(p);
  std::vector<std::byte> gathered;
  for (auto& p : pieces) gathered.insert(gathered.end(), p.begin(), p.end());

  std::jthread sender([&] {
    EXPECT_TRUE(a->send(MessageType::kCommands, text).is_ok());
    EXPECT_TRUE(a->send(MessageType::kBye, std::span<const std::byte>()).is_ok());
    EXPECT_TRUE(a->send(MessageType::kCommands, large).is_ok());
    EXPECT_TRUE(a->send(MessageType::kCommands, compressible).is_ok());
    EXPECT_TRUE(a->send(MessageType::kCommands, parts).is_ok());
  });
  Message m;
  ASSERT_TRUE(b->receive(m, 10s).is_ok());
  EXPECT_TRUE(m.encrypted);
  EXPECT_EQ(m.text(), "glBegin");
  EXPECT_EQ(m.wire_length, text.size() + kEncryptionTagSize);
  ASSERT_TRUE(b->receive(m, 10s).is_ok());
  EXPECT_EQ(m.type, MessageType::kBye);
  EXPECT_TRUE(m.payload.empty());
  ASSERT_TRUE(b->receive(m, 10s).is_ok());
  EXPECT_FALSE(m.compressed);
  EXPECT_TRUE(same_bytes(m.bytes(), large));
  ASSERT_TRUE(b->receive(m, 10s).is_ok());
  EXPECT_TRUE(m.compressed);
  EXPECT_TRUE(m.encrypted);
  EXPECT_LT(m.wire_length, compressible.size() / 4);
  EXPECT_TRUE(same_bytes(m.bytes(), compressible));
  ASSERT_TRUE(b->receive(m, 10s).is_ok());
  EXPECT_TRUE(same_bytes(m.bytes(), gathered));
  sender.join();

  // The other direction has a key of its own.
  ASSERT_TRUE(b->send_text(MessageType::kReply, "done").is_ok());
  ASSERT_TRUE(a->receive(m, 10s).is_ok());
  EXPECT_EQ(m.text(), "done");
  EXPECT_EQ(m.sequence, 1u);
  ConnectionStats s = a->stats();
  EXPECT_EQ(s.bytes_received_wire, kHeaderSize + 4 + kEncryptionTagSize);
  EXPECT_EQ(s.bytes_received_raw, kHeaderSize + 4);
}

TEST(Encryption, AFlippedPayloadByteFailsTheReceiver) {
  Tapped t;
  auto payload = testing::random_payload(5000, 4);
  ASSERT_TRUE(t.a->send(MessageType::kCommands, payload).is_ok());
  auto bytes = t.take();
  bytes[kHeaderSize + 1234] ^= std::byte{0x01};
  t.give(bytes);
  Message m;
  Status s = t.b->receive(m, 5s);
  ASSERT_FALSE(s.is_ok());
  EXPECT_TRUE(
      s.message().starts_with("message authentication failed: COMMANDS message "
                              "(sequence 1, 5016 bytes) from socketpair"))
      << s.message();
  // The connection stays failed: nothing more of that stream is read.
  ASSERT_TRUE(t.a->send(MessageType::kCommands, payload).is_ok());
  t.give(t.take());
  EXPECT_EQ(t.b->receive(m, 5s).message(), s.message());
}

TEST(Encryption, AFlippedHeaderByteFailsTheReceiver) {
  Tapped t;
  ASSERT_TRUE(t.a->send_text(MessageType::kCommands, "glEnd").is_ok());
  auto bytes = t.take();
  // COMMANDS (6) becomes REPLY (7): a header that passes every check but the tag's.
  bytes[6] ^= std::byte{0x01};
  t.give(bytes);
  Message m;
  Status s = t.b->receive(m, 5s);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("message authentication failed: REPLY message (sequence 1"),
            std::string::npos)
      << s.message();
}

TEST(Encryption, AReplayedOrDroppedMessageIsRefused) {
  Tapped t;
  ASSERT_TRUE(t.a->send_text(MessageType::kCommands, "one").is_ok());
  ASSERT_TRUE(t.a->send_text(MessageType::kCommands, "two").is_ok());
  auto first = t.take();
  (void)t.take();
  t.give(first);
  t.give(first);
  Message m;
  ASSERT_TRUE(t.b->receive(m, 5s).is_ok());
  EXPECT_EQ(m.text(), "one");
  // The nonce is the sequence, so an old message cannot pass as a new one either.
  EXPECT_EQ(t.b->receive(m, 5s).message(), "sequence 1, expected 2");
}

TEST(Encryption, OtherKeysFailTheReceiver) {
  Tapped t;
  t.b->enable_encryption(key_of(2), key_of(99));
  ASSERT_TRUE(t.a->send_text(MessageType::kCommands, "hello").is_ok());
  t.give(t.take());
  Message m;
  EXPECT_NE(t.b->receive(m, 5s).message().find("sealed with another key"), std::string::npos);
}

TEST(Encryption, APlainMessageOnAnEncryptedConnectionIsRefused) {
  auto pair = transport_pair();
  ASSERT_TRUE(pair.is_ok());
  Connection b(std::move(pair->second));
  b.enable_encryption(key_of(2), key_of(1));
  auto header = testing::raw_header(MessageType::kCommands, 4, 1);
  std::span<const std::byte> parts[] = {header, bytes_of("draw")};
  ASSERT_TRUE(pair->first->write(parts).is_ok());
  Message m;
  Status s = b.receive(m, 5s);
  EXPECT_TRUE(s.message().starts_with("unencrypted COMMANDS message (sequence 1) from socketpair"))
      << s.message();
  EXPECT_TRUE(s.message().ends_with("on an encrypted connection: refused")) << s.message();
}

TEST(Encryption, AnEncryptedMessageOnAPlainConnectionIsRefused) {
  auto pair = transport_pair();
  ASSERT_TRUE(pair.is_ok());
  Connection b(std::move(pair->second));
  auto header = testing::raw_header(MessageType::kCommands, 20, 1, kFlagEncrypted, 4);
  auto body = testing::random_payload(20, 1);
  std::span<const std::byte> parts[] = {header, body};
  ASSERT_TRUE(pair->first->write(parts).is_ok());
  Message m;
  EXPECT_NE(b.receive(m, 5s).message().find("whose handshake agreed on no encryption"),
            std::string::npos);
}

TEST(Encryption, HeaderChecksCountTheTag) {
  auto check = [](std::uint64_t length, std::uint32_t raw, std::uint32_t flags) {
    MessageHeader h;
    h.type = static_cast<std::uint16_t>(MessageType::kCommands);
    h.flags = flags;
    h.length = length;
    h.raw_length = raw;
    h.sequence = 1;
    Status s = validate_header(h, 1024, 1);
    return s.is_ok() ? std::string("ok") : s.message();
  };
  EXPECT_EQ(check(16, 0, kFlagEncrypted), "ok");
  EXPECT_EQ(check(15, 0, kFlagEncrypted),
            "encrypted message of 15 bytes is shorter than its 16-byte tag");
  // A payload of the limit exactly still fits with its tag.
  EXPECT_EQ(check(1024 + 16, 1024, kFlagEncrypted), "ok");
  EXPECT_EQ(check(1025 + 16, 1025, kFlagEncrypted), "message length 1025 exceeds limit 1024");
  EXPECT_EQ(check(116, 99, kFlagEncrypted),
            "uncompressed message with raw length 99 but length 100 (after the tag)");
  EXPECT_EQ(check(16, 10, kFlagEncrypted | kFlagZstd), "compressed message with an empty payload");
  EXPECT_EQ(check(30, 1000, kFlagEncrypted | kFlagZstd), "ok");
}

// ---- The handshake ----

ServerInfo server_info() {
  ServerInfo info;
  info.vendor = "Mesa";
  info.renderer = "llvmpipe";
  info.version = "4.5";
  info.shading_language_version = "4.50";
  info.compression = true;
  return info;
}

// Accepts one client, then answers every COMMANDS with a REPLY of the same bytes until the
// client ends; `result` is the handshake's, `failure` how the stream ended.
struct EchoServer {
  std::span<const std::byte> secret;
  std::unique_ptr<Listener> listener;
  Result<ClientHello> result = Status::error("server did not run");
  Status failure;
  int echoed = 0;
  std::jthread thread;

  void start() {
    auto l = listen(*parse_address("tcp://127.0.0.1:0"));
    ASSERT_TRUE(l) << l.error();
    listener = std::move(*l);
    thread = std::jthread([this] {
      auto conn = listener->accept(10s);
      if (conn) serve(**conn);
    });
  }
  // The same on a connection the test made.
  void start_on(std::unique_ptr<Connection> conn) {
    thread = std::jthread([this, c = std::move(conn)] { serve(*c); });
  }
  void serve(Connection& conn) {
    result = server_handshake(conn, secret, server_info());
    if (!result) return;
    Message m;
    for (;;) {
      failure = conn.receive(m, 10s);
      if (!failure.is_ok() || m.type != MessageType::kCommands) break;
      failure = conn.send(MessageType::kReply, m.bytes());
      if (!failure.is_ok()) break;
      ++echoed;
    }
  }
  void wait() {
    if (thread.joinable()) thread.join();
  }
  const Address& address() const { return listener->address(); }
};

HandshakeOptions encrypted() {
  HandshakeOptions o;
  o.encrypt = true;
  return o;
}

TEST(EncryptedHandshake, MessagesGoBothWays) {
  EchoServer server;
  server.secret = bytes_of("wall secret\n");
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  auto info = client_handshake(**client, bytes_of("wall secret\n"), "app", true, encrypted());
  ASSERT_TRUE(info) << info.error();
  EXPECT_TRUE(info->encryption);
  EXPECT_TRUE(info->compression);
  EXPECT_TRUE((*client)->encryption());

  auto small = bytes_of("glClear");
  auto compressible = testing::repetitive_payload(300000);
  auto large = testing::random_payload(24 << 20, 6);
  std::vector<std::span<const std::byte>> payloads = {small, compressible, large, {}};
  Message m;
  for (auto payload : payloads) {
    ASSERT_TRUE((*client)->send(MessageType::kCommands, payload).is_ok());
    ASSERT_TRUE((*client)->receive(m, 20s).is_ok());
    EXPECT_EQ(m.type, MessageType::kReply);
    EXPECT_TRUE(m.encrypted);
    EXPECT_EQ(m.compressed, payload.size() == compressible.size());
    EXPECT_TRUE(same_bytes(m.bytes(), payload));
  }
  ASSERT_TRUE((*client)->send(MessageType::kBye, std::span<const std::byte>()).is_ok());
  server.wait();
  ASSERT_TRUE(server.result) << server.result.error();
  EXPECT_TRUE(server.result->wants_encryption);
  EXPECT_TRUE(server.result->encryption);
  EXPECT_EQ(server.echoed, 4);
  EXPECT_TRUE(server.failure.is_ok()) << server.failure.message();
}

TEST(EncryptedHandshake, WrongSecretIsRefused) {
  EchoServer server;
  server.secret = bytes_of("right");
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  auto info = client_handshake(**client, bytes_of("wrong"), "app", false, encrypted());
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().find("refused the connection: authentication failed"), std::string::npos)
      << info.error();
  server.wait();
  EXPECT_FALSE(server.result);
}

TEST(EncryptedHandshake, AClientWithoutASecretCannotAsk) {
  EchoServer server;
  server.secret = bytes_of("s");
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  auto info = client_handshake(**client, {}, "app", false, encrypted());
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().find("encryption needs a shared secret"), std::string::npos)
      << info.error();
  EXPECT_TRUE((*client)->is_closed());
  server.wait();
  EXPECT_FALSE(server.result);
}

TEST(EncryptedHandshake, AServerWithoutASecretRefuses) {
  EchoServer server;  // no secret
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  auto info = client_handshake(**client, bytes_of("mine"), "app", false, encrypted());
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().find("refused the connection: encryption was asked for, but this "
                              "server has no shared secret"),
            std::string::npos)
      << info.error();
  server.wait();
  ASSERT_FALSE(server.result);
}

TEST(EncryptedHandshake, PlainCommandsAfterAnEncryptedWelcomeAreRefused) {
  EchoServer server;
  server.secret = bytes_of("k");
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  // The handshake by hand, without turning encryption on at the end.
  ClientHello hello;
  hello.wants_encryption = true;
  hello.name = "sneaky";
  Buffer hello_bytes = encode_hello(hello);
  ASSERT_TRUE((*client)->send(MessageType::kHello, hello_bytes.span()).is_ok());
  Message m;
  ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
  ASSERT_EQ(m.type, MessageType::kChallenge);
  ASSERT_TRUE((*client)->send(MessageType::kAuth, hmac_sha256(bytes_of("k"), m.bytes())).is_ok());
  ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
  ASSERT_EQ(m.type, MessageType::kWelcome);
  auto info = decode_welcome(m.bytes());
  ASSERT_TRUE(info) << info.error();
  EXPECT_TRUE(info->encryption);
  ASSERT_TRUE((*client)->send_text(MessageType::kCommands, "in clear").is_ok());
  server.wait();
  ASSERT_TRUE(server.result) << server.result.error();
  EXPECT_EQ(server.echoed, 0);
  EXPECT_TRUE(server.failure.message().starts_with("unencrypted COMMANDS message (sequence 3)"))
      << server.failure.message();
}

TEST(EncryptedHandshake, AClientRefusesEncryptionItDidNotAskFor) {
  auto l = listen(*parse_address("tcp://127.0.0.1:0"));
  ASSERT_TRUE(l) << l.error();
  std::jthread fake([&] {
    auto conn = (*l)->accept(10s);
    if (!conn) return;
    Message m;
    if (!(*conn)->receive(m, 10s).is_ok()) return;
    std::array<std::byte, kChallengeSize> challenge{};
    (void)(*conn)->send(MessageType::kChallenge, challenge);
    if (!(*conn)->receive(m, 10s).is_ok()) return;
    ServerInfo info = server_info();
    info.compression = false;
    info.encryption = true;
    (void)(*conn)->send(MessageType::kWelcome, encode_welcome(info).span());
    (void)(*conn)->receive(m, 5s);
  });
  auto client = connect((*l)->address());
  ASSERT_TRUE(client) << client.error();
  auto info = client_handshake(**client, bytes_of("s"), "app", false);
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().find("the server turned encryption on, which this client did not ask"),
            std::string::npos)
      << info.error();
}

// Someone between client and server who changes WELCOME (here the vendor string, which
// travels in clear) cannot go unnoticed: WELCOME is part of the keys, so the client's keys
// are not the server's and its first encrypted message fails on the server.
TEST(EncryptedHandshake, AChangedWelcomeBreaksTheChannel) {
  auto client_pair = transport_pair();
  auto server_pair = transport_pair();
  ASSERT_TRUE(client_pair.is_ok() && server_pair.is_ok());
  Connection client(std::move(client_pair->first));
  EchoServer server;
  server.secret = bytes_of("shared");
  server.start_on(std::make_unique<Connection>(std::move(server_pair->second)));
  Transport& to_client = *client_pair->second;
  Transport& to_server = *server_pair->first;
  // Where the vendor's first byte is in what the server sends: CHALLENGE (header and 32
  // bytes), WELCOME's header, then key 1's u32 key and u32 size.
  constexpr std::size_t kFlipAt = kHeaderSize + kChallengeSize + kHeaderSize + 8;
  auto pump = [](Transport& in, Transport& out, std::size_t flip) {
    std::vector<std::byte> buf(65536);
    std::size_t seen = 0;
    for (;;) {
      std::size_t got = 0;
      if (!in.read_some(buf, Clock::now() + 10s, got).is_ok()) break;
      if (flip >= seen && flip < seen + got) buf[flip - seen] ^= std::byte{0x01};
      seen += got;
      std::span<const std::byte> part(buf.data(), got);
      if (!out.write(std::span(&part, 1)).is_ok()) break;
    }
    out.shutdown_write();
  };
  std::jthread up([&] { pump(to_client, to_server, SIZE_MAX); });
  std::jthread down([&] { pump(to_server, to_client, kFlipAt); });

  auto info = client_handshake(client, bytes_of("shared"), "app", false, encrypted());
  ASSERT_TRUE(info) << info.error();
  EXPECT_EQ(info->vendor, "Lesa");  // 'M' ^ 1: the change itself went through
  ASSERT_TRUE(client.send_text(MessageType::kCommands, "glFlush").is_ok());
  server.wait();
  ASSERT_TRUE(server.result) << server.result.error();
  EXPECT_EQ(server.echoed, 0);
  EXPECT_TRUE(server.failure.message().starts_with(
      "message authentication failed: COMMANDS message (sequence 3"))
      << server.failure.message();
  client.close();
  to_client.shutdown();
  to_server.shutdown();
}

}  // namespace
}  // namespace tessera::net
