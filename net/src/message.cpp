#include "tessera/net/message.h"

#include <cstdio>
#include <string>

#include "le.h"

namespace tessera::net {

namespace {

std::string hex32(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

// The magic's four bytes as characters where printable, so a peer speaking HTTP or TLS
// shows up as such in the log.
std::string magic_text(std::uint32_t v) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    auto c = static_cast<unsigned char>((v >> (8 * i)) & 0xFF);
    if (c >= 0x20 && c < 0x7F) {
      s += static_cast<char>(c);
    } else {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\x%02x", c);
      s += esc;
    }
  }
  return s;
}

}  // namespace

bool is_known_message_type(std::uint16_t type) {
  return type >= static_cast<std::uint16_t>(MessageType::kHello) &&
         type <= static_cast<std::uint16_t>(MessageType::kBye);
}

std::string_view message_type_name(MessageType type) {
  switch (type) {
    case MessageType::kHello:
      return "HELLO";
    case MessageType::kChallenge:
      return "CHALLENGE";
    case MessageType::kAuth:
      return "AUTH";
    case MessageType::kWelcome:
      return "WELCOME";
    case MessageType::kRefused:
      return "REFUSED";
    case MessageType::kCommands:
      return "COMMANDS";
    case MessageType::kReply:
      return "REPLY";
    case MessageType::kError:
      return "ERROR";
    case MessageType::kBye:
      return "BYE";
  }
  return "unknown";
}

void encode_header(const MessageHeader& h, std::span<std::byte, kHeaderSize> out) {
  std::byte* p = out.data();
  le::store<std::uint32_t>(p + 0, h.magic);
  le::store<std::uint16_t>(p + 4, h.version);
  le::store<std::uint16_t>(p + 6, h.type);
  le::store<std::uint32_t>(p + 8, h.flags);
  le::store<std::uint32_t>(p + 12, h.raw_length);
  le::store<std::uint64_t>(p + 16, h.length);
  le::store<std::uint64_t>(p + 24, h.sequence);
}

HeaderBytes encode_header(const MessageHeader& header) {
  HeaderBytes bytes;
  encode_header(header, bytes);
  return bytes;
}

MessageHeader decode_header(std::span<const std::byte, kHeaderSize> bytes) {
  const std::byte* p = bytes.data();
  MessageHeader h;
  h.magic = le::load<std::uint32_t>(p + 0);
  h.version = le::load<std::uint16_t>(p + 4);
  h.type = le::load<std::uint16_t>(p + 6);
  h.flags = le::load<std::uint32_t>(p + 8);
  h.raw_length = le::load<std::uint32_t>(p + 12);
  h.length = le::load<std::uint64_t>(p + 16);
  h.sequence = le::load<std::uint64_t>(p + 24);
  return h;
}

Status validate_header(const MessageHeader& h, std::uint64_t max_length,
                       std::uint64_t expected_sequence) {
  if (h.magic != kMagic) {
    return Status::error("bad magic " + hex32(h.magic) + " \"" + magic_text(h.magic) +
                         "\" (expected " + hex32(kMagic) + " \"TSRA\")");
  }
  if (h.version != kProtocolVersion) {
    return Status::error("protocol version " + std::to_string(h.version) +
                         " not supported (this side speaks " + std::to_string(kProtocolVersion) +
                         ")");
  }
  if (!is_known_message_type(h.type)) {
    return Status::error("unknown message type " + std::to_string(h.type));
  }
  if ((h.flags & ~kKnownFlags) != 0) {
    return Status::error("unknown flags " + hex32(h.flags & ~kKnownFlags) + " in a " +
                         std::string(message_type_name(static_cast<MessageType>(h.type))) +
                         " message");
  }
  const bool encrypted = (h.flags & kFlagEncrypted) != 0;
  if (encrypted && h.length < kEncryptionTagSize) {
    return Status::error("encrypted message of " + std::to_string(h.length) +
                         " bytes is shorter than its " + std::to_string(kEncryptionTagSize) +
                         "-byte tag");
  }
  // The tag is not part of the limit: a payload of exactly the limit can still be encrypted.
  const std::uint64_t length = h.length - (encrypted ? kEncryptionTagSize : 0);
  if (length > max_length) {
    return Status::error("message length " + std::to_string(length) + " exceeds limit " +
                         std::to_string(max_length));
  }
  if (h.raw_length > max_length) {
    return Status::error("message raw length " + std::to_string(h.raw_length) + " exceeds limit " +
                         std::to_string(max_length));
  }
  if ((h.flags & kFlagZstd) == 0 && h.raw_length != length) {
    return Status::error("uncompressed message with raw length " + std::to_string(h.raw_length) +
                         " but length " + std::to_string(length) +
                         (encrypted ? " (after the tag)" : ""));
  }
  if ((h.flags & kFlagZstd) != 0 && (length == 0 || h.raw_length == 0)) {
    return Status::error("compressed message with an empty payload");
  }
  if (h.sequence != expected_sequence) {
    return Status::error("sequence " + std::to_string(h.sequence) + ", expected " +
                         std::to_string(expected_sequence));
  }
  return Status::ok();
}

}  // namespace tessera::net
