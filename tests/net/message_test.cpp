#include <gtest/gtest.h>

#include <cstring>

#include "tessera/net/buffer.h"
#include "tessera/net/message.h"
#include "test_util.h"

namespace tessera::net {
namespace {

MessageHeader sample() {
  MessageHeader h;
  h.type = static_cast<std::uint16_t>(MessageType::kCommands);
  h.flags = kFlagZstd;
  h.raw_length = 0x01020304;
  h.length = 0x1122334455667788;
  h.sequence = 0x0102030405060708;
  return h;
}

TEST(MessageHeader, RoundTripsAndIsLittleEndian) {
  MessageHeader h = sample();
  HeaderBytes b = encode_header(h);
  EXPECT_EQ(decode_header(b), h);
  // "TSRA" as bytes, version 1, type 6, flags 1.
  const unsigned char expected_start[] = {0x54, 0x53, 0x52, 0x41, 1,    0,    6,    0,
                                          1,    0,    0,    0,    0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(std::memcmp(b.data(), expected_start, sizeof expected_start), 0);
  EXPECT_EQ(std::to_integer<int>(b[16]), 0x88);
  EXPECT_EQ(std::to_integer<int>(b[23]), 0x11);
  EXPECT_EQ(std::to_integer<int>(b[24]), 0x08);
  EXPECT_EQ(std::to_integer<int>(b[31]), 0x01);
}

MessageHeader valid(std::uint64_t length = 100, std::uint64_t sequence = 3) {
  MessageHeader h;
  h.type = static_cast<std::uint16_t>(MessageType::kReply);
  h.length = length;
  h.raw_length = static_cast<std::uint32_t>(length);
  h.sequence = sequence;
  return h;
}

std::string check(const MessageHeader& h, std::uint64_t limit = kDefaultMaxMessageLength,
                  std::uint64_t seq = 3) {
  Status s = validate_header(h, limit, seq);
  return s.is_ok() ? "ok" : s.message();
}

TEST(MessageHeader, ValidHeaderPasses) {
  EXPECT_EQ(check(valid()), "ok");
  EXPECT_EQ(check(valid(0)), "ok");
  MessageHeader z = valid(50);
  z.flags = kFlagZstd;
  z.raw_length = 5000;
  EXPECT_EQ(check(z), "ok");
  EXPECT_EQ(check(valid(kDefaultMaxMessageLength)), "ok");
}

TEST(MessageHeader, BadMagic) {
  MessageHeader h = valid();
  h.magic = 0x20544547;  // "GET "
  EXPECT_EQ(check(h), "bad magic 0x20544547 \"GET \" (expected 0x41525354 \"TSRA\")");
  h.magic = 0x00000001;
  EXPECT_EQ(check(h),
            "bad magic 0x00000001 \"\\x01\\x00\\x00\\x00\" (expected 0x41525354 \"TSRA\")");
}

TEST(MessageHeader, BadVersion) {
  MessageHeader h = valid();
  h.version = 2;
  EXPECT_EQ(check(h), "protocol version 2 not supported (this side speaks 1)");
}

TEST(MessageHeader, UnknownType) {
  MessageHeader h = valid();
  h.type = 0;
  EXPECT_EQ(check(h), "unknown message type 0");
  h.type = 10;
  EXPECT_EQ(check(h), "unknown message type 10");
}

TEST(MessageHeader, UnknownFlags) {
  MessageHeader h = valid();
  // Bits 0 (zstd) and 1 (encrypted) are known; every other one is an error.
  h.flags = 0x80000006;
  EXPECT_EQ(check(h), "unknown flags 0x80000004 in a REPLY message");
}

TEST(MessageHeader, LengthOverLimit) {
  EXPECT_EQ(check(valid(1234567890)), "message length 1234567890 exceeds limit 268435456");
  EXPECT_EQ(check(valid(1025), 1024), "message length 1025 exceeds limit 1024");
  MessageHeader h = valid(~std::uint64_t{0});
  EXPECT_EQ(check(h), "message length 18446744073709551615 exceeds limit 268435456");
}

TEST(MessageHeader, RawLengthOverLimit) {
  MessageHeader h = valid(10);
  h.flags = kFlagZstd;
  h.raw_length = 2000;
  EXPECT_EQ(check(h, 1024), "message raw length 2000 exceeds limit 1024");
}

TEST(MessageHeader, RawLengthMustMatchWhenUncompressed) {
  MessageHeader h = valid(10);
  h.raw_length = 11;
  EXPECT_EQ(check(h), "uncompressed message with raw length 11 but length 10");
}

TEST(MessageHeader, CompressedMustNotBeEmpty) {
  MessageHeader h = valid(0);
  h.flags = kFlagZstd;
  EXPECT_EQ(check(h), "compressed message with an empty payload");
}

TEST(MessageHeader, Sequence) {
  EXPECT_EQ(check(valid(10, 5)), "sequence 5, expected 3");
  EXPECT_EQ(check(valid(10, 2)), "sequence 2, expected 3");
}

TEST(MessageHeader, CheckOrderMagicFirst) {
  MessageHeader h = valid(1u << 30, 9);
  h.magic = 0;
  h.version = 7;
  EXPECT_TRUE(check(h).starts_with("bad magic"));
  h.magic = kMagic;
  EXPECT_TRUE(check(h).starts_with("protocol version 7"));
}

TEST(MessageType, Names) {
  EXPECT_EQ(message_type_name(MessageType::kHello), "HELLO");
  EXPECT_EQ(message_type_name(MessageType::kCommands), "COMMANDS");
  EXPECT_EQ(message_type_name(MessageType::kBye), "BYE");
  EXPECT_EQ(message_type_name(static_cast<MessageType>(77)), "unknown");
  EXPECT_FALSE(is_known_message_type(0));
  EXPECT_TRUE(is_known_message_type(9));
  EXPECT_FALSE(is_known_message_type(10));
}

TEST(Buffer, GrowsKeepsContentsAndAligns) {
  Buffer b;
  EXPECT_TRUE(b.empty());
  b.append(testing::bytes_of("abc"));
  b.append(testing::bytes_of("def"));
  ASSERT_EQ(b.size(), 6u);
  EXPECT_EQ(std::memcmp(b.data(), "abcdef", 6), 0);
  b.resize(3);
  b.append(testing::bytes_of("xyz"));
  EXPECT_EQ(std::memcmp(b.data(), "abcxyz", 6), 0);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b.data()) % 16, 0u);
  Buffer copy = b;
  EXPECT_EQ(std::memcmp(copy.data(), "abcxyz", 6), 0);
  std::size_t cap = b.capacity();
  b.clear();
  b.resize_discarding(cap);
  EXPECT_EQ(b.capacity(), cap);
  b.release();
  EXPECT_EQ(b.capacity(), 0u);
}

}  // namespace
}  // namespace tessera::net
