#include "tessera/net/handshake.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "fd.h"
#include "le.h"
#include "sockets.h"
#include "tessera/log.h"
#include "tessera/net/crypto.h"

namespace tessera::net {

namespace {

constexpr std::size_t kMaxSecretSize = 64 * 1024;
constexpr std::uint32_t kKnownClientFlags = kClientWantsZstd | kClientWantsEncryption;

// Length of the valid UTF-8 sequence at the start of `s`, or 0 when it is not one (overlong
// forms, surrogates and code points past U+10FFFF included).
std::size_t utf8_sequence(std::string_view s) {
  auto b = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
  unsigned char c = b(0);
  if (c < 0x80) return 1;
  std::size_t n;
  std::uint32_t cp;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
    cp = c & 0x1F;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    cp = c & 0x0F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    cp = c & 0x07;
  } else {
    return 0;
  }
  if (s.size() < n) return 0;
  for (std::size_t i = 1; i < n; ++i) {
    if ((b(i) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b(i) & 0x3F);
  }
  if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF))) return 0;
  if (cp >= 0xD800 && cp <= 0xDFFF) return 0;
  return n;
}

bool is_valid_utf8(std::string_view s) {
  while (!s.empty()) {
    std::size_t n = utf8_sequence(s);
    if (n == 0) return false;
    s.remove_prefix(n);
  }
  return true;
}

// Invalid bytes become '?', and the result is cut to `limit` bytes between characters.
std::string clean_utf8(std::string_view s, std::size_t limit) {
  std::string out;
  while (!s.empty()) {
    std::size_t n = utf8_sequence(s);
    std::string_view piece = n == 0 ? std::string_view("?") : s.substr(0, n);
    if (out.size() + piece.size() > limit) break;
    out += piece;
    s.remove_prefix(n == 0 ? 1 : n);
  }
  return out;
}

class Writer {
 public:
  void u32(std::uint32_t v) {
    std::byte b[4];
    le::store<std::uint32_t>(b, v);
    buf_.append(b);
  }
  void bytes(std::string_view s) { buf_.append(std::as_bytes(std::span(s.data(), s.size()))); }
  Buffer take() { return std::move(buf_); }

 private:
  Buffer buf_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> data) : data_(data) {}
  bool u32(std::uint32_t& v) {
    if (data_.size() < 4) return false;
    v = le::load<std::uint32_t>(data_.data());
    data_ = data_.subspan(4);
    return true;
  }
  bool bytes(std::size_t n, std::span<const std::byte>& out) {
    if (data_.size() < n) return false;
    out = data_.first(n);
    data_ = data_.subspan(n);
    return true;
  }
  std::size_t left() const { return data_.size(); }

 private:
  std::span<const std::byte> data_;
};

std::string as_string(std::span<const std::byte> b) {
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

void put_string(Writer& w, WelcomeKey key, std::string_view value) {
  w.u32(static_cast<std::uint32_t>(key));
  w.u32(static_cast<std::uint32_t>(value.size()));
  w.bytes(value);
}

std::string describe(const Message& m) {
  return std::string(message_type_name(m.type)) + " (" + std::to_string(m.payload.size()) +
         " bytes)";
}

Deadline deadline_after(std::chrono::milliseconds timeout) {
  return Clock::now() + timeout;
}

std::optional<std::chrono::milliseconds> time_left(Deadline deadline) {
  auto left = std::chrono::duration_cast<std::chrono::milliseconds>(*deadline - Clock::now());
  return std::max(left, std::chrono::milliseconds(0));
}

// What went wrong while waiting for `what`, for the error text.
std::string wait_failure(const Status& s, std::string_view what) {
  switch (s.code()) {
    case Status::Code::kTimeout:
      return "no " + std::string(what) + " in time";
    case Status::Code::kEndOfStream:
      return "the peer closed the connection instead of sending " + std::string(what);
    default:
      return "expected " + std::string(what) + ": " + s.message();
  }
}

}  // namespace

Buffer encode_hello(const ClientHello& hello) {
  std::string name = clean_utf8(hello.name, kMaxClientNameLength);
  Writer w;
  w.u32(hello.protocol_version);
  w.u32((hello.wants_zstd ? kClientWantsZstd : 0) |
        (hello.wants_encryption ? kClientWantsEncryption : 0));
  w.u32(static_cast<std::uint32_t>(name.size()));
  w.bytes(name);
  if (hello.wants_encryption) {
    w.bytes({reinterpret_cast<const char*>(hello.nonce.data()), hello.nonce.size()});
  }
  return w.take();
}

Result<ClientHello> decode_hello(std::span<const std::byte> payload) {
  Reader r(payload);
  ClientHello hello;
  std::uint32_t flags = 0, name_length = 0;
  if (!r.u32(hello.protocol_version) || !r.u32(flags) || !r.u32(name_length)) {
    return Status::error("HELLO of " + std::to_string(payload.size()) +
                         " bytes is shorter than its 12 fixed bytes");
  }
  if (hello.protocol_version != kProtocolVersion) {
    return Status::error("protocol version " + std::to_string(hello.protocol_version) +
                         " not supported (this server speaks " + std::to_string(kProtocolVersion) +
                         ")");
  }
  if ((flags & ~kKnownClientFlags) != 0) {
    return Status::error("unknown client flags " + std::to_string(flags & ~kKnownClientFlags));
  }
  hello.wants_zstd = (flags & kClientWantsZstd) != 0;
  hello.wants_encryption = (flags & kClientWantsEncryption) != 0;
  if (name_length > kMaxClientNameLength) {
    return Status::error("client name of " + std::to_string(name_length) + " bytes (at most " +
                         std::to_string(kMaxClientNameLength) + ")");
  }
  std::span<const std::byte> name, nonce;
  const std::size_t nonce_size = hello.wants_encryption ? kClientNonceSize : 0;
  if (!r.bytes(name_length, name) || !r.bytes(nonce_size, nonce) || r.left() != 0) {
    return Status::error(
        "HELLO of " + std::to_string(payload.size()) + " bytes does not match its name length " +
        std::to_string(name_length) +
        (nonce_size != 0 ? " and " + std::to_string(nonce_size) + "-byte nonce" : std::string()));
  }
  if (nonce_size != 0) std::memcpy(hello.nonce.data(), nonce.data(), nonce_size);
  hello.name = as_string(name);
  if (!is_valid_utf8(hello.name)) return Status::error("client name is not UTF-8");
  return hello;
}

Buffer encode_welcome(const ServerInfo& info) {
  Writer w;
  put_string(w, WelcomeKey::kVendor, info.vendor);
  put_string(w, WelcomeKey::kRenderer, info.renderer);
  put_string(w, WelcomeKey::kVersion, info.version);
  put_string(w, WelcomeKey::kShadingLanguageVersion, info.shading_language_version);
  put_string(w, WelcomeKey::kExtensions, info.extensions);
  if (!info.core_version.empty()) {
    put_string(w, WelcomeKey::kCoreVersion, info.core_version);
    put_string(w, WelcomeKey::kCoreShadingLanguageVersion, info.core_shading_language_version);
    put_string(w, WelcomeKey::kCoreExtensions, info.core_extensions);
  }
  if (!info.es_version.empty()) {
    put_string(w, WelcomeKey::kEsVersion, info.es_version);
    put_string(w, WelcomeKey::kEsShadingLanguageVersion, info.es_shading_language_version);
    put_string(w, WelcomeKey::kEsExtensions, info.es_extensions);
  }
  w.u32(static_cast<std::uint32_t>(WelcomeKey::kLimits));
  w.u32(static_cast<std::uint32_t>(4 + 8 * info.limits.size()));
  w.u32(static_cast<std::uint32_t>(info.limits.size()));
  for (auto [pname, value] : info.limits) {
    w.u32(pname);
    w.u32(static_cast<std::uint32_t>(value));
  }
  w.u32(static_cast<std::uint32_t>(WelcomeKey::kCompression));
  w.u32(4);
  w.u32(info.compression ? 1 : 0);
  w.u32(static_cast<std::uint32_t>(WelcomeKey::kEncryption));
  w.u32(4);
  w.u32(info.encryption ? 1 : 0);
  return w.take();
}

Result<ServerInfo> decode_welcome(std::span<const std::byte> payload) {
  Reader r(payload);
  ServerInfo info;
  while (r.left() != 0) {
    std::uint32_t key = 0, size = 0;
    std::span<const std::byte> value;
    if (!r.u32(key) || !r.u32(size) || !r.bytes(size, value)) {
      return Status::error("WELCOME is cut inside an entry");
    }
    auto bad = [&](const std::string& why) {
      return Status::error("WELCOME entry " + std::to_string(key) + " of " + std::to_string(size) +
                           " bytes: " + why);
    };
    // A yes/no entry: a u32 of 0 or 1.
    auto flag = [&](bool* out) {
      Reader f(value);
      std::uint32_t v = 0;
      if (size != 4 || !f.u32(v) || v > 1) return false;
      *out = v == 1;
      return true;
    };
    switch (static_cast<WelcomeKey>(key)) {
      case WelcomeKey::kVendor:
        info.vendor = as_string(value);
        break;
      case WelcomeKey::kRenderer:
        info.renderer = as_string(value);
        break;
      case WelcomeKey::kVersion:
        info.version = as_string(value);
        break;
      case WelcomeKey::kShadingLanguageVersion:
        info.shading_language_version = as_string(value);
        break;
      case WelcomeKey::kExtensions:
        info.extensions = as_string(value);
        break;
      case WelcomeKey::kCoreVersion:
        info.core_version = as_string(value);
        break;
      case WelcomeKey::kCoreShadingLanguageVersion:
        info.core_shading_language_version = as_string(value);
        break;
      case WelcomeKey::kCoreExtensions:
        info.core_extensions = as_string(value);
        break;
      case WelcomeKey::kEsVersion:
        info.es_version = as_string(value);
        break;
      case WelcomeKey::kEsShadingLanguageVersion:
        info.es_shading_language_version = as_string(value);
        break;
      case WelcomeKey::kEsExtensions:
        info.es_extensions = as_string(value);
        break;
      case WelcomeKey::kLimits: {
        Reader limits(value);
        std::uint32_t count = 0;
        if (!limits.u32(count) || limits.left() != std::uint64_t{count} * 8) {
          return bad("limits count does not match the size");
        }
        info.limits.clear();
        for (std::uint32_t i = 0; i < count; ++i) {
          std::uint32_t pname = 0, v = 0;
          (void)limits.u32(pname);
          (void)limits.u32(v);
          info.limits.emplace_back(pname, static_cast<std::int32_t>(v));
        }
        break;
      }
      case WelcomeKey::kCompression:
        if (!flag(&info.compression)) return bad("compression is not a u32 0 or 1");
        break;
      case WelcomeKey::kEncryption:
        if (!flag(&info.encryption)) return bad("encryption is not a u32 0 or 1");
        break;
      default:
        // A later server may describe more; what this client does not know it ignores.
        break;
    }
  }
  return info;
}

Result<ServerInfo> client_handshake(Connection& connection, std::span<const std::byte> secret,
                                    std::string_view client_name, bool wants_zstd,
                                    const HandshakeOptions& options) {
  auto give_up = [&](const std::string& why) -> Status {
    connection.close();
    return Status::error("handshake with " + connection.peer() + " failed: " + why);
  };
  if (connection.kind() != TransportKind::kTcp && connection.kind() != TransportKind::kUnix) {
    return Status::error("no handshake over a " +
                         std::string(transport_kind_name(connection.kind())) +
                         " connection: there is no server on the other side");
  }
  if (options.encrypt && secret.empty()) {
    return give_up(
        "encryption needs a shared secret to make its keys from, and this client has none "
        "(give it a secret file)");
  }
  Deadline deadline = deadline_after(options.timeout);
  ClientHello hello;
  hello.name = std::string(client_name);
  hello.wants_zstd = wants_zstd;
  hello.wants_encryption = options.encrypt;
  if (options.encrypt) {
    if (Status r = random_bytes(hello.nonce); !r.is_ok()) return give_up(r.message());
  }
  Buffer hello_bytes = encode_hello(hello);
  Transcript transcript;
  transcript.add(hello_bytes.span());
  if (Status s = connection.send(MessageType::kHello, hello_bytes.span()); !s.is_ok()) {
    return give_up("sending HELLO: " + s.message());
  }

  // A server refuses with REFUSED at any step; its reason is the most useful error there is.
  auto expect = [&](MessageType type, std::string_view what, Message& m) -> Status {
    Status s = connection.receive(m, time_left(deadline));
    if (!s.is_ok()) return give_up(wait_failure(s, what));
    if (m.type == MessageType::kRefused) {
      connection.close();
      return Status::error(connection.peer() + " refused the connection: " + std::string(m.text()));
    }
    if (m.type != type) return give_up("expected " + std::string(what) + ", got " + describe(m));
    return Status::ok();
  };

  Message m;
  if (Status s = expect(MessageType::kChallenge, "CHALLENGE", m); !s.is_ok()) return s;
  if (m.payload.size() != kChallengeSize) {
    return give_up("CHALLENGE of " + std::to_string(m.payload.size()) + " bytes, expected " +
                   std::to_string(kChallengeSize));
  }
  transcript.add(m.bytes());
  Sha256Digest mac = hmac_sha256(secret, m.bytes());
  if (Status s = connection.send(MessageType::kAuth, mac); !s.is_ok()) {
    return give_up("sending AUTH: " + s.message());
  }
  if (Status s = expect(MessageType::kWelcome, "WELCOME", m); !s.is_ok()) return s;
  auto info = decode_welcome(m.bytes());
  if (!info) return give_up(info.error());
  if (info->compression && !wants_zstd) {
    return give_up("the server turned compression on, which this client did not ask for");
  }
  if (info->encryption != options.encrypt) {
    return give_up(options.encrypt
                       ? "the server did not turn on the encryption this client asked for"
                       : "the server turned encryption on, which this client did not ask for");
  }
  connection.set_compression(info->compression);
  if (options.encrypt) {
    transcript.add(m.bytes());
    ChannelKeys keys = derive_channel_keys(secret, transcript.finish());
    connection.enable_encryption(keys.client_to_server, keys.server_to_client);
  }
  return info;
}

Result<ClientHello> server_handshake(Connection& connection, std::span<const std::byte> secret,
                                     const ServerInfo& info, const HandshakeOptions& options) {
  auto refuse = [&](const std::string& why) -> Status {
    log_warn("refusing " + connection.peer() + ": " + why);
    (void)connection.close_with(MessageType::kRefused, why, options.refusal_linger);
    return Status::error("refused " + connection.peer() + ": " + why);
  };
  Deadline deadline = deadline_after(options.timeout);

  Message m;
  Status s = connection.receive(m, time_left(deadline));
  if (!s.is_ok()) return refuse(wait_failure(s, "HELLO"));
  if (m.type != MessageType::kHello) return refuse("expected HELLO, got " + describe(m));
  auto hello = decode_hello(m.bytes());
  if (!hello) return refuse(hello.error());
  if (hello->wants_encryption && secret.empty()) {
    return refuse(
        "encryption was asked for, but this server has no shared secret to make its keys "
        "from (start crserver with --secret-file)");
  }
  Transcript transcript;
  transcript.add(m.bytes());

  std::array<std::byte, kChallengeSize> challenge;
  if (Status r = random_bytes(challenge); !r.is_ok()) {
    log_error(r.message());
    return refuse("the server cannot make a challenge");
  }
  transcript.add(challenge);
  if (Status w = connection.send(MessageType::kChallenge, challenge); !w.is_ok()) {
    connection.close();
    return Status::error("handshake with " + connection.peer() + ": " + w.message());
  }

  s = connection.receive(m, time_left(deadline));
  if (!s.is_ok()) return refuse(wait_failure(s, "AUTH"));
  if (m.type != MessageType::kAuth) return refuse("expected AUTH, got " + describe(m));
  Sha256Digest expected = hmac_sha256(secret, challenge);
  if (!constant_time_equal(m.bytes(), expected)) {
    return refuse("authentication failed (wrong secret?)");
  }

  ServerInfo answer = info;
  answer.compression = info.compression && hello->wants_zstd;
  answer.encryption = hello->wants_encryption;
  Buffer welcome = encode_welcome(answer);
  if (Status w = connection.send(MessageType::kWelcome, welcome.span()); !w.is_ok()) {
    connection.close();
    return Status::error("handshake with " + connection.peer() + ": " + w.message());
  }
  connection.set_compression(answer.compression);
  if (answer.encryption) {
    // WELCOME went in clear: being part of the keys, a WELCOME (or HELLO) that someone changed
    // on the way makes the first encrypted message that either side receives fail.
    transcript.add(welcome.span());
    ChannelKeys keys = derive_channel_keys(secret, transcript.finish());
    connection.enable_encryption(keys.server_to_client, keys.client_to_server);
  }
  hello->compression = answer.compression;
  hello->encryption = answer.encryption;
  return hello;
}

Result<std::vector<std::byte>> read_secret_file(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) {
    return Status::error("cannot open the secret file " + path + ": " + detail::errno_text(errno));
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    return Status::error("cannot stat the secret file " + path + ": " + detail::errno_text(errno));
  }
  if (!S_ISREG(st.st_mode)) return Status::error("the secret file " + path + " is no file");
  if ((st.st_mode & 077) != 0) {
    // A secret others can read is no secret, and one others can write lets them choose it.
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return Status::error("the secret file " + path +
                         " can be read or written by other users (mode " + mode +
                         "): make it the owner's alone with chmod 600 " + path);
  }
  std::vector<std::byte> secret;
  std::byte chunk[4096];
  for (;;) {
    ssize_t n = ::read(fd.get(), chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      return Status::error("cannot read the secret file " + path + ": " +
                           detail::errno_text(errno));
    }
    if (n == 0) break;
    secret.insert(secret.end(), chunk, chunk + n);
    if (secret.size() > kMaxSecretSize) {
      return Status::error("the secret file " + path + " is larger than " +
                           std::to_string(kMaxSecretSize) + " bytes: is it the right file?");
    }
  }
  return secret;
}

}  // namespace tessera::net
