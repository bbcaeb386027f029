#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <thread>

#include "tessera/net/crypto.h"
#include "tessera/net/handshake.h"
#include "tessera/net/listener.h"
#include "test_util.h"

namespace tessera::net {
namespace {

using namespace std::chrono_literals;
using testing::bytes_of;

ServerInfo sample_info() {
  ServerInfo info;
  info.vendor = "Mesa";
  info.renderer = "llvmpipe (LLVM 15.0.6, 256 bits)";
  info.version = "4.5 (Compatibility Profile) Mesa 22.3.6";
  info.shading_language_version = "4.50";
  info.extensions = "GL_ARB_multitexture GL_ARB_vertex_buffer_object";
  info.limits = {{0x0D33, 16384}, {0x84E2, 8}, {0x8B4D, -1}};
  info.compression = true;
  return info;
}

// One server connection on a loopback listener: the handshake, then (when it succeeded)
// one message received, or (when it failed) what receiving gives afterwards.
struct OneShotServer {
  std::span<const std::byte> secret;
  ServerInfo info = sample_info();
  HandshakeOptions options;

  std::unique_ptr<Listener> listener;
  Result<ClientHello> result = Status::error("server did not run");
  Status after;
  Message message;
  ConnectionStats stats;
  std::jthread thread;

  void start() {
    auto l = listen(*parse_address("tcp://127.0.0.1:0"));
    ASSERT_TRUE(l) << l.error();
    listener = std::move(*l);
    thread = std::jthread([this] {
      auto conn = listener->accept(10s);
      if (!conn) {
        result = conn.status();
        return;
      }
      result = server_handshake(**conn, secret, info, options);
      after = (*conn)->receive(message, 5s);
      if (after.is_ok() && message.type == MessageType::kCommands) {
        after = (*conn)->send(MessageType::kReply, message.bytes());
      }
      stats = (*conn)->stats();
    });
  }
  void wait() {
    if (thread.joinable()) thread.join();
  }
  const Address& address() const { return listener->address(); }
};

TEST(Handshake, SucceedsAndAgreesOnCompression) {
  OneShotServer server;
  server.secret = bytes_of("s3cret\n");
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  auto info = client_handshake(**client, bytes_of("s3cret\n"), "glxgears", true);
  ASSERT_TRUE(info) << info.error();
  ServerInfo expected = sample_info();
  EXPECT_EQ(*info, expected);
  EXPECT_TRUE((*client)->compression());

  auto commands = testing::repetitive_payload(100000);
  ASSERT_TRUE((*client)->send(MessageType::kCommands, commands).is_ok());
  Message reply;
  ASSERT_TRUE((*client)->receive(reply, 10s).is_ok());
  EXPECT_TRUE(reply.compressed);
  EXPECT_EQ(reply.payload.size(), commands.size());
  server.wait();
  ASSERT_TRUE(server.result) << server.result.error();
  EXPECT_EQ(server.result->name, "glxgears");
  EXPECT_TRUE(server.result->wants_zstd);
  EXPECT_TRUE(server.result->compression);
  EXPECT_TRUE(server.message.compressed);
}

TEST(Handshake, NoCompressionUnlessBothWantIt) {
  for (auto [client_wants, server_accepts] : {std::pair{true, false}, {false, true}}) {
    OneShotServer server;
    server.info.compression = server_accepts;
    ASSERT_NO_FATAL_FAILURE(server.start());
    auto client = connect(server.address());
    ASSERT_TRUE(client) << client.error();
    // No secret configured is the empty secret on both sides.
    auto info = client_handshake(**client, {}, "app", client_wants);
    ASSERT_TRUE(info) << info.error();
    EXPECT_FALSE(info->compression);
    EXPECT_FALSE((*client)->compression());
    (*client)->close();
    server.wait();
    ASSERT_TRUE(server.result) << server.result.error();
    EXPECT_FALSE(server.result->compression);
  }
}

TEST(Handshake, WrongSecretIsRefused) {
  OneShotServer server;
  server.secret = bytes_of("right");
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  auto info = client_handshake(**client, bytes_of("wrong"), "intruder", false);
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().find("refused the connection: authentication failed"), std::string::npos)
      << info.error();
  EXPECT_TRUE((*client)->is_closed());
  server.wait();
  ASSERT_FALSE(server.result);
  EXPECT_NE(server.result.error().find("authentication failed"), std::string::npos);
  EXPECT_EQ(server.after.code(), Status::Code::kClosed);
}

TEST(Handshake, NothingAfterAWrongMacIsDecoded) {
  OneShotServer server;
  server.secret = bytes_of("right");
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  ClientHello hello;
  hello.name = "pipelining";
  Buffer hello_bytes = encode_hello(hello);
  ASSERT_TRUE((*client)->send(MessageType::kHello, hello_bytes.span()).is_ok());
  Message m;
  ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
  ASSERT_EQ(m.type, MessageType::kChallenge);
  Sha256Digest mac = hmac_sha256(bytes_of("wrong"), m.bytes());
  ASSERT_TRUE((*client)->send(MessageType::kAuth, mac).is_ok());
  // Commands right behind the AUTH, without waiting for WELCOME.
  auto commands = testing::random_payload(200000, 2);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE((*client)->send(MessageType::kCommands, commands).is_ok());
  }
  ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
  EXPECT_EQ(m.type, MessageType::kRefused);
  EXPECT_EQ(m.text(), "authentication failed (wrong secret?)");
  EXPECT_EQ((*client)->receive(m, 10s).code(), Status::Code::kEndOfStream);
  server.wait();
  ASSERT_FALSE(server.result);
  EXPECT_EQ(server.after.code(), Status::Code::kClosed);
  // HELLO and AUTH were the only messages the server ever decoded.
  EXPECT_EQ(server.stats.messages_received, 2u);
}

TEST(Handshake, GarbageInsteadOfHelloIsRefused) {
  OneShotServer server;
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto raw = connect_transport(server.address(), 5s);
  ASSERT_TRUE(raw) << raw.error();
  std::string_view garbage = "GET / HTTP/1.1\r\nHost: wall\r\nAccept: */*\r\n\r\n";
  std::span<const std::byte> part = bytes_of(garbage);
  ASSERT_TRUE((*raw)->write(std::span(&part, 1)).is_ok());
  Connection client(std::move(*raw));
  Message m;
  ASSERT_TRUE(client.receive(m, 10s).is_ok());
  EXPECT_EQ(m.type, MessageType::kRefused);
  EXPECT_TRUE(m.text().starts_with("expected HELLO: bad magic 0x20544547 \"GET \"")) << m.text();
  EXPECT_EQ(client.receive(m, 10s).code(), Status::Code::kEndOfStream);
  server.wait();
  ASSERT_FALSE(server.result);
  EXPECT_NE(server.result.error().find("bad magic"), std::string::npos);
}

TEST(Handshake, OtherMessageInsteadOfHelloIsRefused) {
  OneShotServer server;
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  ASSERT_TRUE((*client)->send_text(MessageType::kCommands, "draw it all").is_ok());
  Message m;
  ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
  EXPECT_EQ(m.type, MessageType::kRefused);
  EXPECT_EQ(m.text(), "expected HELLO, got COMMANDS (11 bytes)");
  server.wait();
  EXPECT_EQ(server.stats.messages_received, 1u);
}

TEST(Handshake, OtherProtocolVersionIsRefused) {
  OneShotServer server;
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  ClientHello hello;
  hello.protocol_version = 2;
  Buffer bytes = encode_hello(hello);
  ASSERT_TRUE((*client)->send(MessageType::kHello, bytes.span()).is_ok());
  Message m;
  ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
  EXPECT_EQ(m.type, MessageType::kRefused);
  EXPECT_EQ(m.text(), "protocol version 2 not supported (this server speaks 1)");
  server.wait();
}

TEST(Handshake, SilentClientTimesOut) {
  OneShotServer server;
  server.options.timeout = 100ms;
  ASSERT_NO_FATAL_FAILURE(server.start());
  auto client = connect(server.address());
  ASSERT_TRUE(client) << client.error();
  Message m;
  ASSERT_TRUE((*client)->receive(m, 10s).is_ok());
  EXPECT_EQ(m.type, MessageType::kRefused);
  EXPECT_EQ(m.text(), "no HELLO in time");
  server.wait();
  EXPECT_FALSE(server.result);
}

TEST(Handshake, ClientTimesOutOnASilentServer) {
  auto l = listen(*parse_address("tcp://127.0.0.1:0"));
  ASSERT_TRUE(l) << l.error();
  auto client = connect((*l)->address());
  ASSERT_TRUE(client) << client.error();
  HandshakeOptions options;
  options.timeout = 100ms;
  auto info = client_handshake(**client, {}, "app", false, options);
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().find("no CHALLENGE in time"), std::string::npos) << info.error();
}

TEST(Handshake, OnlyOverSockets) {
  auto conn = connect("null:");
  ASSERT_TRUE(conn);
  auto info = client_handshake(**conn, {}, "app", false);
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error(),
            "no handshake over a null connection: there is no server on the other side");
}

TEST(HandshakeCodec, HelloRoundTripAndLimits) {
  ClientHello hello;
  hello.wants_zstd = true;
  hello.name = "glmark2 --fullscreen";
  Buffer b = encode_hello(hello);
  auto back = decode_hello(b.span());
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(*back, hello);

  // Cut at 256 bytes between characters: 'é' is two bytes.
  std::string long_name;
  for (int i = 0; i < 200; ++i) long_name += "\xC3\xA9";
  hello.name = "x" + long_name;
  back = decode_hello(encode_hello(hello).span());
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->name.size(), 255u);
  hello.name = "bad\xFFname";
  back = decode_hello(encode_hello(hello).span());
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->name, "bad?name");
}

TEST(HandshakeCodec, HelloErrors) {
  auto hello_bytes = [](std::uint32_t version, std::uint32_t flags, std::uint32_t length,
                        std::string_view name) {
    std::vector<std::byte> v;
    for (std::uint32_t x : {version, flags, length}) {
      for (int i = 0; i < 4; ++i) v.push_back(static_cast<std::byte>(x >> (8 * i)));
    }
    auto n = bytes_of(name);
    v.insert(v.end(), n.begin(), n.end());
    return v;
  };
  auto short_hello = hello_bytes(1, 0, 0, "");
  EXPECT_EQ(decode_hello(std::span<const std::byte>(short_hello).first(8)).error(),
            "HELLO of 8 bytes is shorter than its 12 fixed bytes");
  EXPECT_EQ(decode_hello(hello_bytes(1, 4, 0, "")).error(), "unknown client flags 4");
  // Asking for encryption, the name is followed by the 32-byte nonce, exactly.
  EXPECT_EQ(decode_hello(hello_bytes(1, 2, 3, "abc")).error(),
            "HELLO of 15 bytes does not match its name length 3 and 32-byte nonce");
  auto with_nonce = hello_bytes(1, 2, 3, "abc" + std::string(32, 'n'));
  auto hello = decode_hello(with_nonce);
  ASSERT_TRUE(hello) << hello.error();
  EXPECT_TRUE(hello->wants_encryption);
  EXPECT_EQ(hello->name, "abc");
  EXPECT_EQ(hello->nonce[31], std::byte{'n'});
  with_nonce.push_back(std::byte{0});
  EXPECT_FALSE(decode_hello(with_nonce));
  EXPECT_EQ(decode_hello(hello_bytes(1, 0, 300, std::string(300, 'a'))).error(),
            "client name of 300 bytes (at most 256)");
  EXPECT_EQ(decode_hello(hello_bytes(1, 0, 5, "abc")).error(),
            "HELLO of 15 bytes does not match its name length 5");
  EXPECT_EQ(decode_hello(hello_bytes(1, 0, 2, "abc")).error(),
            "HELLO of 15 bytes does not match its name length 2");
  EXPECT_EQ(decode_hello(hello_bytes(1, 0, 2, "\xC0\x80")).error(), "client name is not UTF-8");
}

TEST(HandshakeCodec, WelcomeRoundTripAndErrors) {
  ServerInfo info = sample_info();
  Buffer b = encode_welcome(info);
  auto back = decode_welcome(b.span());
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(*back, info);

  // A server whose core contexts answer otherwise says what they answer.
  ServerInfo core = info;
  core.core_version = "4.5 (Core Profile) Mesa 22.3.6";
  core.core_shading_language_version = "4.50";
  core.core_extensions = "GL_ARB_debug_output GL_ARB_shader_storage_buffer_object";
  auto core_back = decode_welcome(encode_welcome(core).span());
  ASSERT_TRUE(core_back) << core_back.error();
  EXPECT_EQ(*core_back, core);
  EXPECT_LT(b.size(), encode_welcome(core).size());

  // So does one that makes OpenGL ES contexts.
  ServerInfo es = core;
  es.es_version = "OpenGL ES 3.2 Mesa 22.3.6";
  es.es_shading_language_version = "OpenGL ES GLSL ES 3.20";
  es.es_extensions = "GL_EXT_blend_minmax GL_KHR_debug";
  auto es_back = decode_welcome(encode_welcome(es).span());
  ASSERT_TRUE(es_back) << es_back.error();
  EXPECT_EQ(*es_back, es);

  // A key this client does not know is skipped.
  std::vector<std::byte> extra(b.span().begin(), b.span().end());
  for (std::uint32_t x : {99u, 3u}) {
    for (int i = 0; i < 4; ++i) extra.push_back(static_cast<std::byte>(x >> (8 * i)));
  }
  for (char c : std::string("abc")) extra.push_back(static_cast<std::byte>(c));
  back = decode_welcome(extra);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(*back, info);

  extra.pop_back();
  EXPECT_EQ(decode_welcome(extra).error(), "WELCOME is cut inside an entry");

  std::vector<std::byte> bad_limits;
  for (std::uint32_t x : {6u, 8u, 2u, 0u}) {
    for (int i = 0; i < 4; ++i) bad_limits.push_back(static_cast<std::byte>(x >> (8 * i)));
  }
  EXPECT_EQ(decode_welcome(bad_limits).error(),
            "WELCOME entry 6 of 8 bytes: limits count does not match the size");
  std::vector<std::byte> bad_flag;
  for (std::uint32_t x : {7u, 4u, 2u}) {
    for (int i = 0; i < 4; ++i) bad_flag.push_back(static_cast<std::byte>(x >> (8 * i)));
  }
  EXPECT_EQ(decode_welcome(bad_flag).error(),
            "WELCOME entry 7 of 4 bytes: compression is not a u32 0 or 1");
  bad_flag[0] = std::byte{14};
  EXPECT_EQ(decode_welcome(bad_flag).error(),
            "WELCOME entry 14 of 4 bytes: encryption is not a u32 0 or 1");
  ServerInfo encrypting = info;
  encrypting.encryption = true;
  back = decode_welcome(encode_welcome(encrypting).span());
  ASSERT_TRUE(back) << back.error();
  EXPECT_TRUE(back->encryption);
}

TEST(SecretFile, ReadsExactBytes) {
  testing::TempDir dir;
  std::string path = dir.file("secret");
  {
    std::ofstream out(path, std::ios::binary);
    out << "tile-wall\n";
  }
  ::chmod(path.c_str(), 0600);
  auto secret = read_secret_file(path);
  ASSERT_TRUE(secret) << secret.error();
  std::string text(reinterpret_cast<const char*>(secret->data()), secret->size());
  EXPECT_EQ(text, "tile-wall\n");

  auto missing = read_secret_file(dir.file("none"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("cannot open the secret file"), std::string::npos);
  auto directory = read_secret_file(dir.path());
  ASSERT_FALSE(directory);
  EXPECT_NE(directory.error().find("is no file"), std::string::npos);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << std::string(70000, 'k');
  }
  auto big = read_secret_file(path);
  ASSERT_FALSE(big);
  EXPECT_NE(big.error().find("larger than 65536 bytes"), std::string::npos);
}

TEST(SecretFile, OthersMustNotReadOrWriteIt) {
  testing::TempDir dir;
  std::string path = dir.file("secret");
  {
    std::ofstream out(path, std::ios::binary);
    out << "tile-wall\n";
  }
  for (mode_t mode : {0644, 0640, 0604, 0620, 0602}) {
    ASSERT_EQ(::chmod(path.c_str(), mode), 0);
    auto secret = read_secret_file(path);
    ASSERT_FALSE(secret) << std::oct << mode;
    char text[8];
    std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode));
    EXPECT_EQ(secret.error(), "the secret file " + path +
                                  " can be read or written by other users (mode " + text +
                                  "): make it the owner's alone with chmod 600 " + path);
  }
  for (mode_t mode : {0600, 0400}) {
    ASSERT_EQ(::chmod(path.c_str(), mode), 0);
    EXPECT_TRUE(read_secret_file(path)) << std::oct << mode;
  }
}

}  // namespace
}  // namespace tessera::net
