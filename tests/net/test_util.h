#pragma once

#include <gtest/gtest.h>

#include <stdlib.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tessera/net/message.h"

namespace tessera::net::testing {

// A fresh directory under /tmp, removed with everything in it at the end of the test. Short
// paths: a unix socket path has room for 107 bytes.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = "/tmp/tsra-net-XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) ADD_FAILURE() << "mkdtemp failed";
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(std::string_view name) const { return path_ + "/" + std::string(name); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Deterministic bytes that zstd cannot shrink.
inline std::vector<std::byte> random_payload(std::size_t n, std::uint32_t seed) {
  std::vector<std::byte> v(n);
  std::mt19937_64 rng(seed);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t r = rng();
    for (int k = 0; k < 8; ++k) v[i + k] = static_cast<std::byte>(r >> (8 * k));
  }
  for (; i < n; ++i) v[i] = static_cast<std::byte>(rng());
  return v;
}

// Bytes that compress well, like a command buffer full of repeated calls.
inline std::vector<std::byte> repetitive_payload(std::size_t n) {
  std::vector<std::byte> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::byte>((i / 8) % 7 + (i % 8));
  return v;
}

inline std::span<const std::byte> bytes_of(std::string_view s) {
  return std::as_bytes(std::span(s.data(), s.size()));
}

// A header as a peer would write it by hand, to feed a Connection raw bytes.
inline HeaderBytes raw_header(MessageType type, std::uint64_t length, std::uint64_t sequence,
                              std::uint32_t flags = 0, std::uint32_t raw_length = 0xFFFFFFFF) {
  MessageHeader h;
  h.type = static_cast<std::uint16_t>(type);
  h.flags = flags;
  h.length = length;
  h.raw_length = raw_length == 0xFFFFFFFF ? static_cast<std::uint32_t>(length) : raw_length;
  h.sequence = sequence;
  return encode_header(h);
}

}  // namespace tessera::net::testing
