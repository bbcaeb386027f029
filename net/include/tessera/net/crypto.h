#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "tessera/net/status.h"

// Just enough cryptography for the handshake: SHA-256 (FIPS 180-4), HMAC-SHA256 (RFC 2104)
// and random bytes. Tessera has no TLS and does not want a dependency for 32 bytes of MAC.
namespace tessera::net {

using Sha256Digest = std::array<std::byte, 32>;

class Sha256 {
 public:
  Sha256();
  void update(std::span<const std::byte> data);
  // Ends the hash; the object must not be updated afterwards.
  Sha256Digest finish();

 private:
  void compress(const std::byte* block);

  std::array<std::uint32_t, 8> state_;
  std::array<std::byte, 64> block_;
  std::size_t block_used_ = 0;
  std::uint64_t total_bytes_ = 0;
};

Sha256Digest sha256(std::span<const std::byte> data);
Sha256Digest hmac_sha256(std::span<const std::byte> key, std::span<const std::byte> data);

// Compares without an early exit, so the time taken says nothing about where a forged MAC
// first differs.
bool constant_time_equal(std::span<const std::byte> a, std::span<const std::byte> b);

// Fills `out` from getrandom(2).
Status random_bytes(std::span<std::byte> out);

}  // namespace tessera::net
