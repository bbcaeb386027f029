#include <gtest/gtest.h>

#include <zstd.h>

#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

#include "tessera/net/connection.h"
#include "tessera/net/listener.h"
#include "test_util.h"

namespace tessera::net {
namespace {

using namespace std::chrono_literals;
using testing::bytes_of;
using testing::raw_header;

constexpr std::size_t kMiB = 1 << 20;

// A Connection whose peer is a bare transport, to feed it bytes no Connection would send.
struct RawPeer {
  std::unique_ptr<Transport> raw;
  std::unique_ptr<Connection> conn;

  explicit RawPeer(ConnectionOptions options = {}) {
    auto pair = transport_pair();
    EXPECT_TRUE(pair.is_ok()) << pair.error();
    raw = std::move(pair->first);
    conn = std::make_unique<Connection>(std::move(pair->second), options);
  }

  void write(std::span<const std::byte> bytes) {
    ASSERT_TRUE(raw->write(std::span(&bytes, 1)).is_ok());
  }
  void write(const HeaderBytes& header) { write(std::span<const std::byte>(header)); }
};

std::vector<std::byte> concat(std::span<const std::span<const std::byte>> parts) {
  std::vector<std::byte> all;
  for (auto p : parts) all.insert(all.end(), p.begin(), p.end());
  return all;
}

bool same_bytes(std::span<const std::byte> a, std::span<const std::byte> b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size()) == 0);
}

TEST(Connection, PairCarriesTypesPayloadsAndSequences) {
  auto pair = connection_pair();
  ASSERT_TRUE(pair) << pair.error();
  auto& [a, b] = *pair;
  ASSERT_TRUE(a->send_text(MessageType::kCommands, "first").is_ok());
  ASSERT_TRUE(a->send(MessageType::kBye, std::span<const std::byte>()).is_ok());
  Message m;
  ASSERT_TRUE(b->receive(m, 5s).is_ok());
  EXPECT_EQ(m.type, MessageType::kCommands);
  EXPECT_EQ(m.sequence, 1u);
  EXPECT_EQ(m.text(), "first");
  EXPECT_FALSE(m.compressed);
  ASSERT_TRUE(b->receive(m, 5s).is_ok());
  EXPECT_EQ(m.type, MessageType::kBye);
  EXPECT_EQ(m.sequence, 2u);
  EXPECT_TRUE(m.payload.empty());
  // Each direction has its own sequence.
  ASSERT_TRUE(b->send_text(MessageType::kReply, "back").is_ok());
  ASSERT_TRUE(a->receive(m, 5s).is_ok());
  EXPECT_EQ(m.sequence, 1u);
  EXPECT_EQ(m.text(), "back");
}

TEST(Connection, GatherOfManyPartsArrivesAsOnePayload) {
  auto pair = connection_pair();
  ASSERT_TRUE(pair) << pair.error();
  std::vector<std::vector<std::byte>> pieces;
  for (int i = 0; i < 150; ++i) {
    // Empty parts among them, and more parts than one sendmsg batch.
    pieces.push_back(testing::random_payload(static_cast<std::size_t>((i * 37) % 300), i));
  }
  std::vector<std::span<const std::byte>> parts(pieces.begin(), pieces.end());
  ASSERT_TRUE(pair->first->send(MessageType::kCommands, parts).is_ok());
  Message m;
  ASSERT_TRUE(pair->second->receive(m, 5s).is_ok());
  EXPECT_TRUE(same_bytes(m.bytes(), concat(parts)));
}

TEST(Connection, EndOfStreamBetweenMessages) {
  RawPeer p;
  p.raw->shutdown();
  Message m;
  EXPECT_EQ(p.conn->receive(m, 5s).code(), Status::Code::kEndOfStream);
  EXPECT_EQ(p.conn->receive(m, 5s).code(), Status::Code::kEndOfStream);
}

TEST(Connection, TruncatedPayloadIsAnError) {
  RawPeer p;
  p.write(raw_header(MessageType::kCommands, 100, 1));
  p.write(testing::random_payload(10, 1));
  p.raw->shutdown();
  Message m;
  Status s = p.conn->receive(m, 5s);
  EXPECT_EQ(s.code(), Status::Code::kError);
  EXPECT_EQ(s.message(),
            "the peer closed the connection inside a COMMANDS message (10 of 100 payload bytes)");
  // The failure sticks.
  EXPECT_EQ(p.conn->receive(m, 5s).message(), s.message());
}

TEST(Connection, TruncatedHeaderIsAnError) {
  RawPeer p;
  HeaderBytes h = raw_header(MessageType::kCommands, 100, 1);
  p.write(std::span<const std::byte>(h).first(20));
  p.raw->shutdown();
  Message m;
  Status s = p.conn->receive(m, 5s);
  EXPECT_EQ(s.code(), Status::Code::kError);
  EXPECT_EQ(s.message(), "the peer closed the connection inside a message header (20 of 32 bytes)");
}

TEST(Connection, SequenceIsChecked) {
  RawPeer p;
  p.write(raw_header(MessageType::kCommands, 3, 1));
  p.write(bytes_of("abc"));
  p.write(raw_header(MessageType::kCommands, 3, 3));
  p.write(bytes_of("def"));
  Message m;
  ASSERT_TRUE(p.conn->receive(m, 5s).is_ok());
  EXPECT_EQ(m.text(), "abc");
  Status s = p.conn->receive(m, 5s);
  EXPECT_EQ(s.message(), "sequence 3, expected 2");
  EXPECT_EQ(p.conn->send_text(MessageType::kReply, "x").message(), "sequence 3, expected 2");
}

TEST(Connection, ReceiveFailureStillLetsTheOwnerSayWhy) {
  RawPeer p;
  p.write(bytes_of("GET / HTTP/1.1\r\nHost: example\r\n\r\n"));
  Message m;
  Status s = p.conn->receive(m, 5s);
  ASSERT_EQ(s.code(), Status::Code::kError);
  EXPECT_TRUE(s.message().starts_with("bad magic 0x20544547 \"GET \"")) << s.message();
  EXPECT_TRUE(p.conn->close_with(MessageType::kError, s.message(), 100ms).is_ok());
  EXPECT_TRUE(p.conn->is_closed());

  // The peer reads the ERROR and then the end of the stream.
  Connection reader(std::move(p.raw));
  ASSERT_TRUE(reader.receive(m, 5s).is_ok());
  EXPECT_EQ(m.type, MessageType::kError);
  EXPECT_EQ(m.text(), s.message());
  EXPECT_EQ(reader.receive(m, 5s).code(), Status::Code::kEndOfStream);
}

TEST(Connection, LengthLimitOnReceive) {
  ConnectionOptions options;
  options.max_message_length = 1024;
  RawPeer p(options);
  p.write(raw_header(MessageType::kCommands, 2000, 1));
  Message m;
  EXPECT_EQ(p.conn->receive(m, 5s).message(), "message length 2000 exceeds limit 1024");
}

TEST(Connection, LengthLimitOnSendLeavesTheConnectionUsable) {
  ConnectionOptions options;
  options.max_message_length = 1024;
  auto pair = connection_pair(options);
  ASSERT_TRUE(pair) << pair.error();
  auto big = testing::random_payload(2000, 1);
  Status s = pair->first->send(MessageType::kCommands, big);
  EXPECT_EQ(s.message(), "cannot send a COMMANDS of 2000 bytes: the limit is 1024");
  ASSERT_TRUE(pair->first->send_text(MessageType::kCommands, "small").is_ok());
  Message m;
  ASSERT_TRUE(pair->second->receive(m, 5s).is_ok());
  EXPECT_EQ(m.sequence, 1u);
  EXPECT_EQ(m.text(), "small");
}

TEST(Connection, AHeaderAloneDoesNotGetItsWholeLength) {
  // A peer that claims 200 MiB and sends 10 bytes: the receiver holds kilobytes, not the claim.
  {
    RawPeer p;
    p.write(raw_header(MessageType::kCommands, 200 * kMiB, 1));
    p.write(testing::random_payload(10, 1));
    Message m;
    EXPECT_EQ(p.conn->receive(m, 20ms).code(), Status::Code::kTimeout);
    EXPECT_LT(p.conn->receive_buffer_bytes(), kMiB);
  }
  // A real large message, in pieces with timeouts between them: the buffer grows as its
  // bytes arrive and the payload is whole.
  RawPeer p;
  auto payload = testing::random_payload(3 * kMiB + 123, 2);
  p.write(raw_header(MessageType::kCommands, payload.size(), 1));
  std::span<const std::byte> rest(payload);
  Message m;
  // Pieces smaller than the socket's buffer, so that a write with nobody reading returns.
  for (int i = 0; i < 20; ++i) {
    p.write(rest.first(64 << 10));
    rest = rest.subspan(64 << 10);
    EXPECT_EQ(p.conn->receive(m, 20ms).code(), Status::Code::kTimeout);
    const std::size_t got = payload.size() - rest.size();
    EXPECT_LE(p.conn->receive_buffer_bytes(), 2 * got + (64 << 10)) << "after " << got;
  }
  std::thread writer([&] { p.write(rest); });
  Status s = p.conn->receive(m, 10s);
  writer.join();
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_TRUE(same_bytes(m.bytes(), payload));
}

TEST(Connection, TimeoutKeepsAPartialMessage) {
  RawPeer p;
  Message m;
  EXPECT_EQ(p.conn->receive(m, 20ms).code(), Status::Code::kTimeout);
  EXPECT_EQ(p.conn->receive(m, 0ms).code(), Status::Code::kTimeout);
  HeaderBytes h = raw_header(MessageType::kReply, 10, 1);
  p.write(std::span<const std::byte>(h).first(7));
  EXPECT_EQ(p.conn->receive(m, 20ms).code(), Status::Code::kTimeout);
  p.write(std::span<const std::byte>(h).subspan(7));
  p.write(bytes_of("0123"));
  EXPECT_EQ(p.conn->receive(m, 20ms).code(), Status::Code::kTimeout);
  p.write(bytes_of("456789"));
  ASSERT_TRUE(p.conn->receive(m, 5s).is_ok());
  EXPECT_EQ(m.type, MessageType::kReply);
  EXPECT_EQ(m.text(), "0123456789");
}

TEST(Connection, CloseWakesABlockedReceive) {
  RawPeer p;
  Status got;
  std::thread receiver([&] {
    Message m;
    got = p.conn->receive(m);
  });
  std::this_thread::sleep_for(50ms);
  p.conn->close();
  receiver.join();
  EXPECT_EQ(got.code(), Status::Code::kClosed);
  Message m;
  EXPECT_EQ(p.conn->receive(m).code(), Status::Code::kClosed);
  EXPECT_EQ(p.conn->send_text(MessageType::kBye, "").code(), Status::Code::kClosed);
}

TEST(Connection, CloseWakesABlockedSend) {
  // Nobody reads the other end, so a send larger than the socket buffers blocks.
  RawPeer p;
  auto big = testing::random_payload(32 * kMiB, 1);
  Status got;
  std::thread sender([&] { got = p.conn->send(MessageType::kCommands, big); });
  std::this_thread::sleep_for(100ms);
  p.conn->close();
  sender.join();
  EXPECT_EQ(got.code(), Status::Code::kClosed);
}

TEST(Connection, SendToAVanishedPeerIsAnErrorNotASignal) {
  RawPeer p;
  p.raw.reset();
  auto data = testing::random_payload(4 * kMiB, 1);
  Status s = p.conn->send(MessageType::kCommands, data);
  EXPECT_EQ(s.code(), Status::Code::kError);
  EXPECT_NE(s.message().find("the peer closed the connection"), std::string::npos) << s.message();
}

TEST(Connection, Stats) {
  auto pair = connection_pair();
  ASSERT_TRUE(pair) << pair.error();
  auto data = testing::random_payload(1000, 1);
  ASSERT_TRUE(pair->first->send(MessageType::kCommands, data).is_ok());
  ASSERT_TRUE(pair->first->send_text(MessageType::kBye, "").is_ok());
  Message m;
  ASSERT_TRUE(pair->second->receive(m, 5s).is_ok());
  ASSERT_TRUE(pair->second->receive(m, 5s).is_ok());
  ConnectionStats out = pair->first->stats();
  EXPECT_EQ(out.messages_sent, 2u);
  EXPECT_EQ(out.bytes_sent_raw, 2 * kHeaderSize + 1000);
  EXPECT_EQ(out.bytes_sent_wire, 2 * kHeaderSize + 1000);
  ConnectionStats in = pair->second->stats();
  EXPECT_EQ(in.messages_received, 2u);
  EXPECT_EQ(in.bytes_received_raw, 2 * kHeaderSize + 1000);
  EXPECT_EQ(in.bytes_received_wire, 2 * kHeaderSize + 1000);
  EXPECT_EQ(in.messages_sent, 0u);
}

TEST(Connection, ZstdRoundTrip) {
  auto pair = connection_pair();
  ASSERT_TRUE(pair) << pair.error();
  auto& [a, b] = *pair;
  a->set_compression(true);
  auto head = testing::repetitive_payload(5000);
  auto bulk = testing::repetitive_payload(kMiB);
  std::span<const std::byte> parts[] = {head, bulk, head};
  ASSERT_TRUE(a->send(MessageType::kCommands, parts).is_ok());
  Message m;
  // The receiver decodes without having turned compression on itself.
  ASSERT_TRUE(b->receive(m, 5s).is_ok());
  EXPECT_TRUE(m.compressed);
  EXPECT_LT(m.wire_length, bulk.size() / 10);
  EXPECT_TRUE(same_bytes(m.bytes(), concat(parts)));
  ConnectionStats sent = a->stats();
  EXPECT_EQ(sent.messages_sent_compressed, 1u);
  EXPECT_EQ(sent.bytes_sent_raw, kHeaderSize + concat(parts).size());
  EXPECT_EQ(sent.bytes_sent_wire, kHeaderSize + m.wire_length);
  EXPECT_EQ(b->stats().bytes_received_wire, sent.bytes_sent_wire);
  EXPECT_EQ(b->stats().bytes_received_raw, sent.bytes_sent_raw);
}

TEST(Connection, ZstdSkipsSmallAndIncompressiblePayloads) {
  auto pair = connection_pair();
  ASSERT_TRUE(pair) << pair.error();
  auto& [a, b] = *pair;
  a->set_compression(true);
  auto small = testing::repetitive_payload(100);
  auto noise = testing::random_payload(kMiB, 9);
  // 1 MiB is more than a socketpair holds: the other side must be reading meanwhile.
  std::jthread sender([&] {
    EXPECT_TRUE(a->send(MessageType::kCommands, small).is_ok());
    EXPECT_TRUE(a->send(MessageType::kCommands, noise).is_ok());
  });
  Message m;
  ASSERT_TRUE(b->receive(m, 5s).is_ok());
  EXPECT_FALSE(m.compressed);
  EXPECT_TRUE(same_bytes(m.bytes(), small));
  ASSERT_TRUE(b->receive(m, 5s).is_ok());
  EXPECT_FALSE(m.compressed);
  EXPECT_TRUE(same_bytes(m.bytes(), noise));
  sender.join();
  EXPECT_EQ(a->stats().messages_sent_compressed, 0u);
}

TEST(Connection, BadZstdPayloadIsAnError) {
  RawPeer p;
  p.write(raw_header(MessageType::kCommands, 16, 1, kFlagZstd, 100));
  p.write(testing::random_payload(16, 3));
  Message m;
  Status s = p.conn->receive(m, 5s);
  EXPECT_TRUE(s.message().starts_with("bad zstd payload in a COMMANDS message (raw length 100)"))
      << s.message();
}

TEST(Connection, ZstdRawLengthMustMatch) {
  auto data = testing::repetitive_payload(1000);
  std::vector<std::byte> frame(ZSTD_compressBound(data.size()));
  std::size_t n = ZSTD_compress(frame.data(), frame.size(), data.data(), data.size(), 1);
  ASSERT_FALSE(ZSTD_isError(n));
  frame.resize(n);
  {
    RawPeer p;
    p.write(raw_header(MessageType::kCommands, frame.size(), 1, kFlagZstd, 2000));
    p.write(frame);
    Message m;
    EXPECT_EQ(p.conn->receive(m, 5s).message(),
              "zstd payload of a COMMANDS message decompressed to 1000 bytes, the header says "
              "2000");
  }
  {
    RawPeer p;
    p.write(raw_header(MessageType::kCommands, frame.size(), 1, kFlagZstd, 999));
    p.write(frame);
    Message m;
    EXPECT_TRUE(p.conn->receive(m, 5s).message().starts_with("bad zstd payload"));
  }
}

TEST(Connection, NullSwallowsAndEnds) {
  auto conn = connect("null:");
  ASSERT_TRUE(conn) << conn.error();
  EXPECT_EQ((*conn)->kind(), TransportKind::kNull);
  EXPECT_TRUE((*conn)->send_text(MessageType::kCommands, "gone").is_ok());
  Message m;
  EXPECT_EQ((*conn)->receive(m).code(), Status::Code::kEndOfStream);
  EXPECT_EQ((*conn)->stats().messages_sent, 1u);
}

TEST(Connection, ConnectErrorsSayWhere) {
  auto refused = connect("unix:///tmp/tsra-net-no-such-dir/x.sock");
  ASSERT_FALSE(refused);
  EXPECT_TRUE(refused.error().starts_with("cannot connect to unix:///tmp/tsra-net-no-such-dir"))
      << refused.error();
  EXPECT_FALSE(connect("tcp://127.0.0.1:0"));
  auto bad = connect("tcp://127.0.0.1");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("no port"), std::string::npos);
}

// The server echoes every message back as a REPLY until BYE.
void loopback_echo(const Address& listen_address) {
  auto listener = listen(listen_address);
  ASSERT_TRUE(listener) << listener.error();
  std::jthread server([&] {
    auto conn = (*listener)->accept(10s);
    if (!conn) {
      ADD_FAILURE() << conn.error();
      return;
    }
    Message m;
    for (;;) {
      Status s = (*conn)->receive(m, 30s);
      if (!s.is_ok()) {
        EXPECT_EQ(s.code(), Status::Code::kEndOfStream) << s.message();
        return;
      }
      if (m.type == MessageType::kBye) return;
      // Sending the received payload back in two pieces exercises gather on this side too.
      std::span<const std::byte> halves[] = {m.bytes().first(m.payload.size() / 2),
                                             m.bytes().subspan(m.payload.size() / 2)};
      if (Status w = (*conn)->send(MessageType::kReply, halves); !w.is_ok()) {
        ADD_FAILURE() << w.message();
        return;
      }
    }
  });

  auto client = connect((*listener)->address());
  ASSERT_TRUE(client) << client.error();
  EXPECT_TRUE((*client)->is_local());
  // A packer buffer and two bulk arrays, 64 MiB in all, in one message without a copy.
  auto head = testing::random_payload(4096, 1);
  auto bulk1 = testing::random_payload(48 * kMiB, 2);
  auto bulk2 = testing::random_payload(16 * kMiB - 4096, 3);
  std::span<const std::byte> parts[] = {head, bulk1, bulk2};
  ASSERT_TRUE((*client)->send(MessageType::kCommands, parts).is_ok());
  Message m;
  ASSERT_TRUE((*client)->receive(m, 30s).is_ok());
  EXPECT_EQ(m.type, MessageType::kReply);
  ASSERT_EQ(m.payload.size(), 64 * kMiB);
  EXPECT_TRUE(same_bytes(m.bytes().first(4096), head));
  EXPECT_TRUE(same_bytes(m.bytes().subspan(4096, bulk1.size()), bulk1));
  EXPECT_TRUE(same_bytes(m.bytes().subspan(4096 + bulk1.size()), bulk2));

  // Small messages right after the big one keep their order and sequence.
  for (int i = 0; i < 100; ++i) {
    std::string text = "message " + std::to_string(i);
    ASSERT_TRUE((*client)->send_text(MessageType::kCommands, text).is_ok());
    ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
    EXPECT_EQ(m.text(), text);
    EXPECT_EQ(m.sequence, static_cast<std::uint64_t>(i + 2));
  }
  ASSERT_TRUE((*client)->send_text(MessageType::kBye, "").is_ok());
}

TEST(Loopback, TcpEcho64MiB) {
  auto address = parse_address("tcp://127.0.0.1:0");
  ASSERT_TRUE(address);
  loopback_echo(*address);
}

TEST(Loopback, UnixEcho64MiB) {
  testing::TempDir dir;
  auto address = parse_address("unix://" + dir.file("echo.sock"));
  ASSERT_TRUE(address) << address.error();
  loopback_echo(*address);
}

}  // namespace
}  // namespace tessera::net
