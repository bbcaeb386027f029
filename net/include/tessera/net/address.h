#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "tessera/net/status.h"

namespace tessera::net {

enum class TransportKind { kTcp, kUnix, kFile, kNull };

std::string_view transport_kind_name(TransportKind kind);  // "tcp", "unix", "file", "null"

// Where a connection goes:
//   tcp://HOST:PORT     HOST a name, an IPv4 address or [an IPv6 address]; empty is 127.0.0.1
//   unix:///abs/path    a unix stream socket (the path must be absolute)
//   file:///abs/path    a recording (written by a client, read back for replay)
//   null:               nothing: sends are swallowed, receive sees the end of the stream
struct Address {
  TransportKind kind = TransportKind::kNull;
  std::string host;        // tcp; never empty after parse_address
  std::uint16_t port = 0;  // tcp; 0 only makes sense for listening (the system picks one)
  std::string path;        // unix, file

  std::string to_string() const;
  bool operator==(const Address&) const = default;
};

// The error names what is wrong and shows the accepted forms.
Result<Address> parse_address(std::string_view text);

}  // namespace tessera::net
