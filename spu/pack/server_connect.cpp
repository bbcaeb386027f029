#include "server_connect.h"

#include <chrono>
#include <cstdio>

#include "tessera/net/address.h"
#include "tessera/net/transport.h"

namespace tessera::pack {

const std::string* server_string(const net::ServerInfo& i, unsigned int name, bool core, bool es) {
  if (es && !i.es_version.empty()) {
    switch (name) {
      case 0x1F02:  // GL_VERSION
        return &i.es_version;
      case 0x1F03:  // GL_EXTENSIONS
        return &i.es_extensions;
      case 0x8B8C:  // GL_SHADING_LANGUAGE_VERSION
        return &i.es_shading_language_version;
    }
  }
  if (core && !i.core_version.empty()) {
    switch (name) {
      case 0x1F02:  // GL_VERSION
        return &i.core_version;
      case 0x1F03:  // GL_EXTENSIONS
        return nullptr;
      case 0x8B8C:  // GL_SHADING_LANGUAGE_VERSION
        return &i.core_shading_language_version;
    }
  }
  switch (name) {
    case 0x1F00:  // GL_VENDOR
      return &i.vendor;
    case 0x1F01:  // GL_RENDERER
      return &i.renderer;
    case 0x1F02:  // GL_VERSION
      return &i.version;
    case 0x1F03:  // GL_EXTENSIONS
      return &i.extensions;
    case 0x8B8C:  // GL_SHADING_LANGUAGE_VERSION
      return &i.shading_language_version;
  }
  return nullptr;
}

bool server_makes(const net::ServerInfo& info, int major, int minor, bool core) {
  const std::string& v = core && !info.core_version.empty() ? info.core_version : info.version;
  int has_major = 0, has_minor = 0;
  if (std::sscanf(v.c_str(), "%d.%d", &has_major, &has_minor) != 2) return true;
  return major < has_major || (major == has_major && minor <= has_minor);
}

bool server_makes_es(const net::ServerInfo& info, int major, int minor) {
  int has_major = 0, has_minor = 0;
  if (std::sscanf(info.es_version.c_str(), "OpenGL ES %d.%d", &has_major, &has_minor) != 2)
    return false;
  const bool exists = (major == 2 && minor == 0) || (major == 3 && minor >= 0 && minor <= 2);
  return exists && (major < has_major || (major == has_major && minor <= has_minor));
}

bool open_server_stream(const std::string& where, const std::string& secret_file,
                        const std::string& compress, const std::string& encrypt,
                        const std::string& client_name, ServerStream* out, std::string* error) {
  // Before connecting: a configuration that cannot work is refused whether or not the server
  // is up.
  if (encrypt == "on" && secret_file.empty()) {
    *error = client_name + ".encrypt=on needs a shared secret: set " + client_name +
             ".secret_file (global.secret_file in a configuration file)";
    return false;
  }
  auto addr = net::parse_address(where);
  if (!addr) {
    *error = "server '" + where + "': " + addr.status().message();
    return false;
  }
  auto transport = net::connect_transport(addr.value(), std::chrono::milliseconds(10000));
  if (!transport) {
    *error = "cannot reach the server '" + where + "': " + transport.status().message();
    return false;
  }
  out->conn = std::make_unique<net::Connection>(std::move(transport.value()));
  out->has_server = addr.value().kind == net::TransportKind::kTcp ||
                    addr.value().kind == net::TransportKind::kUnix;
  if (!out->has_server) {
    out->info.vendor = "Tessera";
    out->info.renderer = "Tessera recording (no server)";
    out->info.version = "2.1";
    out->info.shading_language_version = "1.20";
    return true;
  }
  std::vector<std::byte> secret;
  if (!secret_file.empty()) {
    auto s = net::read_secret_file(secret_file);
    if (!s) {
      *error = s.status().message();
      return false;
    }
    secret = std::move(s.value());
  }
  if (encrypt == "on" && secret.empty()) {
    *error = client_name + ".encrypt=on needs a shared secret, and the secret file " + secret_file +
             " is empty";
    return false;
  }
  const bool remote = !out->conn->is_local();
  bool zstd = compress == "on" || (compress == "auto" && remote);
  net::HandshakeOptions options;
  // On this machine there is no one on the path to hide from, and encrypting cuts what
  // loopback carries to about a fifth (docs/hardening.md); without a secret there is nothing
  // to make the keys from.
  options.encrypt = encrypt == "on" || (encrypt == "auto" && remote && !secret.empty());
  auto welcome = net::client_handshake(*out->conn, secret, client_name, zstd, options);
  if (!welcome) {
    *error = "handshake with '" + where + "' failed: " + welcome.status().message();
    return false;
  }
  out->info = std::move(welcome.value());
  return true;
}

}  // namespace tessera::pack

#include <cstring>

#include "tessera/log.h"

namespace tessera::pack {

bool wait_for_reply(net::Connection& conn, std::uint64_t id, net::Message* reply,
                    std::span<const std::byte>* payload, std::string* error,
                    bool (*expected)(void* ctx, std::uint64_t got), void* ctx) {
  for (;;) {
    net::Status s = conn.receive(*reply);
    if (!s.is_ok()) {
      *error = s.message();
      return false;
    }
    if (reply->type == net::MessageType::kError) {
      log_error("the server reported: " + std::string(reply->text()));
      continue;
    }
    if (reply->type != net::MessageType::kReply || reply->bytes().size() < 8) continue;
    std::uint64_t got = 0;
    std::memcpy(&got, reply->bytes().data(), 8);
    if (got == id) {
      *payload = reply->bytes().subspan(8);
      return true;
    }
    if (!expected || !expected(ctx, got))
      log_warn("reply " + std::to_string(got) + " while waiting for " + std::to_string(id));
  }
}

}  // namespace tessera::pack
