#include "tessera/net/address.h"

#include <sys/un.h>

#include <charconv>
#include <string>

namespace tessera::net {

namespace {

constexpr std::string_view kForms =
    "tcp://HOST:PORT, unix:///path/to/socket, file:///path/to/recording or null:";

Status bad(std::string_view text, const std::string& why) {
  return Status::error("bad address \"" + std::string(text) + "\": " + why + " (expected " +
                       std::string(kForms) + ")");
}

Result<Address> parse_tcp(std::string_view text, std::string_view rest) {
  Address a;
  a.kind = TransportKind::kTcp;
  std::string_view port_text;
  if (rest.starts_with('[')) {
    std::size_t close = rest.find(']');
    if (close == std::string_view::npos) return bad(text, "IPv6 address without ']'");
    a.host = std::string(rest.substr(1, close - 1));
    rest.remove_prefix(close + 1);
    if (!rest.starts_with(':')) return bad(text, "no port after the IPv6 address");
    port_text = rest.substr(1);
  } else {
    std::size_t colon = rest.rfind(':');
    if (colon == std::string_view::npos) return bad(text, "no port");
    if (rest.substr(0, colon).find(':') != std::string_view::npos) {
      return bad(text, "an IPv6 address must be written in brackets, e.g. tcp://[::1]:7000");
    }
    a.host = std::string(rest.substr(0, colon));
    port_text = rest.substr(colon + 1);
  }
  if (a.host.find('/') != std::string::npos) return bad(text, "a tcp address has no path");
  if (port_text.empty()) return bad(text, "no port");
  unsigned port = 0;
  auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc() || end != port_text.data() + port_text.size()) {
    return bad(text, "port \"" + std::string(port_text) + "\" is not a number");
  }
  if (port > 65535) return bad(text, "port " + std::string(port_text) + " is above 65535");
  a.port = static_cast<std::uint16_t>(port);
  if (a.host.empty()) a.host = "127.0.0.1";
  return a;
}

Result<Address> parse_path(std::string_view text, std::string_view rest, TransportKind kind) {
  Address a;
  a.kind = kind;
  if (rest.empty()) return bad(text, "no path");
  if (!rest.starts_with('/')) {
    return bad(text, "the path must be absolute: " + std::string(transport_kind_name(kind)) +
                         ":// followed by /path (three slashes)");
  }
  if (rest.find('\0') != std::string_view::npos) return bad(text, "NUL in the path");
  a.path = std::string(rest);
  if (kind == TransportKind::kUnix && a.path.size() >= sizeof(sockaddr_un::sun_path)) {
    return bad(text, "a unix socket path is at most " +
                         std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " bytes");
  }
  return a;
}

}  // namespace

std::string_view transport_kind_name(TransportKind kind) {
  switch (kind) {
    case TransportKind::kTcp:
      return "tcp";
    case TransportKind::kUnix:
      return "unix";
    case TransportKind::kFile:
      return "file";
    case TransportKind::kNull:
      return "null";
  }
  return "unknown";
}

std::string Address::to_string() const {
  switch (kind) {
    case TransportKind::kTcp:
      if (host.find(':') != std::string::npos) {
        return "tcp://[" + host + "]:" + std::to_string(port);
      }
      return "tcp://" + host + ":" + std::to_string(port);
    case TransportKind::kUnix:
      return "unix://" + path;
    case TransportKind::kFile:
      return "file://" + path;
    case TransportKind::kNull:
      return "null:";
  }
  return "unknown:";
}

Result<Address> parse_address(std::string_view text) {
  if (text.empty()) return bad(text, "empty");
  std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return bad(text, "no scheme");
  std::string_view scheme = text.substr(0, colon);
  std::string_view rest = text.substr(colon + 1);
  if (scheme == "null") {
    if (rest.empty() || rest == "//") return Address{};
    return bad(text, "null: takes nothing after the colon");
  }
  if (scheme != "tcp" && scheme != "unix" && scheme != "file") {
    return bad(text, "unknown scheme \"" + std::string(scheme) + "\"");
  }
  if (!rest.starts_with("//")) {
    return bad(text, "\"" + std::string(scheme) + ":\" must be followed by //");
  }
  rest.remove_prefix(2);
  if (scheme == "tcp") return parse_tcp(text, rest);
  return parse_path(text, rest, scheme == "unix" ? TransportKind::kUnix : TransportKind::kFile);
}

}  // namespace tessera::net
