#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tessera/net/buffer.h"
#include "tessera/net/connection.h"
#include "tessera/net/status.h"

// The handshake of docs/wire-format.md ("Handshake"): HELLO, CHALLENGE, AUTH, then WELCOME
// or REFUSED.
namespace tessera::net {

inline constexpr std::size_t kChallengeSize = 32;
inline constexpr std::size_t kMaxClientNameLength = 256;
inline constexpr std::uint32_t kClientWantsZstd = 1u << 0;
// The client asks for the encrypted channel; its HELLO then ends in a fresh random nonce.
inline constexpr std::uint32_t kClientWantsEncryption = 1u << 1;
inline constexpr std::size_t kClientNonceSize = 32;

// WELCOME keys.
enum class WelcomeKey : std::uint32_t {
  kVendor = 1,
  kRenderer = 2,
  kVersion = 3,
  kShadingLanguageVersion = 4,
  kExtensions = 5,
  kLimits = 6,
  kCompression = 7,
  // What a core-profile context of the server answers, when that differs from the
  // compatibility context's entries above (a server whose backend makes core contexts).
  kCoreVersion = 8,
  kCoreShadingLanguageVersion = 9,
  kCoreExtensions = 10,
  // What an OpenGL ES context of the server answers, when its backend makes them (a client
  // offers ES contexts only then).
  kEsVersion = 11,
  kEsShadingLanguageVersion = 12,
  kEsExtensions = 13,
  // u32 0/1: the channel is encrypted from the next message on, both directions.
  kEncryption = 14,
};

struct ServerInfo {
  std::string vendor;
  std::string renderer;
  std::string version;
  std::string shading_language_version;
  std::string extensions;  // space-separated
  // A core-profile context's version, GLSL version and extensions; empty when the server's
  // core contexts answer as the entries above (its backend makes compatibility contexts).
  std::string core_version;
  std::string core_shading_language_version;
  std::string core_extensions;  // space-separated
  // An OpenGL ES context's; empty when the server makes none.
  std::string es_version;
  std::string es_shading_language_version;
  std::string es_extensions;                                   // space-separated
  std::vector<std::pair<std::uint32_t, std::int32_t>> limits;  // pname, value
  // Given to server_handshake: whether this server accepts compression when a client asks.
  // Returned by client_handshake: whether it was agreed.
  bool compression = false;
  // Returned by client_handshake: whether the channel is encrypted. server_handshake decides
  // it alone: a server encrypts whenever a client asks and it has a secret.
  bool encryption = false;

  bool operator==(const ServerInfo&) const = default;
};

struct ClientHello {
  std::uint32_t protocol_version = kProtocolVersion;
  bool wants_zstd = false;
  bool wants_encryption = false;
  std::string name;
  // Sent only with wants_encryption: the client's share of what makes the keys unique to
  // this connection.
  std::array<std::byte, kClientNonceSize> nonce{};
  // Set by server_handshake: compression agreed, both directions; the same for encryption.
  bool compression = false;
  bool encryption = false;

  bool operator==(const ClientHello&) const = default;
};

struct HandshakeOptions {
  // For the whole handshake. A server must not wait forever for a peer that says nothing.
  std::chrono::milliseconds timeout{10000};
  // How long a server keeps draining a refused peer so it can read the reason.
  std::chrono::milliseconds refusal_linger{250};
  // Client: ask for the encrypted channel, and fail unless the server turns it on. Needs a
  // non-empty secret (the keys come from it).
  bool encrypt = false;
};

// Client side. On success compression and encryption are set on `connection` as agreed. On
// failure (the server refused, with its reason in the error, or the exchange broke) the
// connection is closed. Only tcp and unix connections have a handshake: a recording or null: has no
// server.
Result<ServerInfo> client_handshake(Connection& connection, std::span<const std::byte> secret,
                                    std::string_view client_name, bool wants_zstd,
                                    const HandshakeOptions& options = {});

// Server side, on a freshly accepted connection and before anything else is received. A
// peer that sends anything but HELLO, an unsupported version, anything but AUTH after the
// challenge, or a wrong MAC, or that asks for encryption from a server without a secret,
// gets REFUSED with the reason and is closed: nothing it sent after that is decoded. On
// success WELCOME carries `info` (with compression and encryption decided) and both are set
// on `connection`.
Result<ClientHello> server_handshake(Connection& connection, std::span<const std::byte> secret,
                                     const ServerInfo& info, const HandshakeOptions& options = {});

// The shared secret: the bytes of the file, exactly (a trailing newline is part of it).
// Refuses a file that group or others may read or write (the error says to chmod 600 it),
// and one over 64 KiB.
Result<std::vector<std::byte>> read_secret_file(const std::string& path);

// Payload codecs, used by the helpers above and exposed for tests and tools. The encoders
// cut an over-long client name at a UTF-8 character boundary.
Buffer encode_hello(const ClientHello& hello);
Result<ClientHello> decode_hello(std::span<const std::byte> payload);
Buffer encode_welcome(const ServerInfo& info);
Result<ServerInfo> decode_welcome(std::span<const std::byte> payload);

}  // namespace tessera::net
