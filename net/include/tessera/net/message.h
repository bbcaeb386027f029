#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "tessera/net/buffer.h"
#include "tessera/net/status.h"

// Message framing of docs/wire-format.md ("Messages").
namespace tessera::net {

inline constexpr std::uint32_t kMagic = 0x41525354;  // "TSRA" in little-endian byte order
inline constexpr std::uint16_t kProtocolVersion = 1;
inline constexpr std::size_t kHeaderSize = 32;
inline constexpr std::uint32_t kFlagZstd = 1u << 0;
// The payload is XChaCha20-Poly1305 ciphertext followed by its 16-byte tag (docs/wire-format.md,
// "Encryption"); only on a connection whose handshake agreed on it.
inline constexpr std::uint32_t kFlagEncrypted = 1u << 1;
inline constexpr std::uint32_t kKnownFlags = kFlagZstd | kFlagEncrypted;
inline constexpr std::size_t kEncryptionTagSize = 16;
inline constexpr std::uint64_t kDefaultMaxMessageLength = std::uint64_t{256} << 20;
// raw_length is a u32 field: no payload can be larger, whatever a connection's limit says.
inline constexpr std::uint64_t kLargestMessageLength = 0xFFFFFFFFu;

enum class MessageType : std::uint16_t {
  kHello = 1,
  kChallenge = 2,
  kAuth = 3,
  kWelcome = 4,
  kRefused = 5,
  kCommands = 6,
  kReply = 7,
  kError = 8,
  kBye = 9,
};

bool is_known_message_type(std::uint16_t type);
// "HELLO", "COMMANDS", ...; "unknown" for a number that is no type.
std::string_view message_type_name(MessageType type);

// The 32 header bytes, field by field. `type` is the raw number: a decoded header may carry
// one that validate_header() refuses.
struct MessageHeader {
  std::uint32_t magic = kMagic;
  std::uint16_t version = kProtocolVersion;
  std::uint16_t type = 0;
  std::uint32_t flags = 0;
  std::uint32_t raw_length = 0;
  std::uint64_t length = 0;
  std::uint64_t sequence = 0;

  bool operator==(const MessageHeader&) const = default;
};

using HeaderBytes = std::array<std::byte, kHeaderSize>;

void encode_header(const MessageHeader& header, std::span<std::byte, kHeaderSize> out);
HeaderBytes encode_header(const MessageHeader& header);
// Only splits the bytes into fields; validate_header() judges them.
MessageHeader decode_header(std::span<const std::byte, kHeaderSize> bytes);

// Checks a received header as the doc requires, in this order: magic, version, type, flags,
// the tag's room in an encrypted message, length (less the tag) and raw_length against
// `max_length`, raw_length == length (less the tag) when uncompressed, and
// `expected_sequence`. Whether encryption is on is the connection's to check. The error says what
// was wrong, e.g. "bad magic 0x12345678 (expected 0x41525354 "TSRA")", "message length 1234567890
// exceeds limit 268435456", "sequence 5, expected 3".
Status validate_header(const MessageHeader& header, std::uint64_t max_length,
                       std::uint64_t expected_sequence);

// A received message. The payload is already decompressed.
struct Message {
  MessageType type = MessageType::kBye;
  std::uint64_t sequence = 0;
  // Payload bytes as they travelled: the compressed size when `compressed`, the tag included
  // when `encrypted`.
  std::uint64_t wire_length = 0;
  bool compressed = false;
  bool encrypted = false;
  Buffer payload;

  std::span<const std::byte> bytes() const { return payload.span(); }
  // The payload as text, for REFUSED and ERROR.
  std::string_view text() const {
    return {reinterpret_cast<const char*>(payload.data()), payload.size()};
  }
};

}  // namespace tessera::net
