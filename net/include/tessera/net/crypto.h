#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "tessera/net/status.h"

// The cryptography of the handshake and of the encrypted channel, all of it libsodium's:
// SHA-256 and HMAC-SHA256 for AUTH, BLAKE2b for the channel's keys, XChaCha20-Poly1305 for
// its messages, the system's random bytes. None of it is written by hand: a hand-made hash
// passes its known-answer vectors and can still be slow, leak through timing or fail on an
// input no vector has.
namespace tessera::net {

using Sha256Digest = std::array<std::byte, 32>;

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(std::span<const std::byte> data);
  // Ends the hash; the object must not be updated afterwards.
  Sha256Digest finish();

 private:
  // libsodium's crypto_hash_sha256_state (104 bytes), kept opaque so that this header does
  // not bring sodium.h to every user of the net library.
  alignas(16) std::array<std::byte, 128> state_;
};

Sha256Digest sha256(std::span<const std::byte> data);
// Any key length, the empty key included (RFC 2104: a key longer than a block is hashed).
Sha256Digest hmac_sha256(std::span<const std::byte> key, std::span<const std::byte> data);

// Compares without an early exit, so the time taken says nothing about where a forged MAC
// first differs. Spans of different sizes are unequal (the sizes are no secret).
bool constant_time_equal(std::span<const std::byte> a, std::span<const std::byte> b);

// Fills `out` from the system's random source (getrandom). An error only when libsodium
// could not start.
Status random_bytes(std::span<std::byte> out);

// Overwrites secret bytes in a way the compiler does not drop as a dead store.
void wipe(std::span<std::byte> bytes);

// The encrypted channel (docs/wire-format.md, "Encryption"). One key per direction,
// derived from the shared secret and a digest of the handshake's HELLO, CHALLENGE and
// WELCOME, which carry both sides' fresh random nonces.
inline constexpr std::size_t kChannelKeySize = 32;
inline constexpr std::size_t kChannelTagSize = 16;
using ChannelKey = std::array<std::byte, kChannelKeySize>;
using ChannelTag = std::array<std::byte, kChannelTagSize>;

struct ChannelKeys {
  ChannelKey client_to_server{};
  ChannelKey server_to_client{};
  ~ChannelKeys();
};

// BLAKE2b-256 of the handshake messages' payloads, each preceded by its u64 length, so that
// no two different handshakes give the same input.
class Transcript {
 public:
  Transcript();
  void add(std::span<const std::byte> payload);
  std::array<std::byte, 32> finish();

 private:
  // crypto_generichash_state (384 bytes, 64-aligned), opaque for the reason above.
  alignas(64) std::array<std::byte, 448> state_;
};

// Both keys from the secret (which must not be empty) and the transcript's digest.
ChannelKeys derive_channel_keys(std::span<const std::byte> secret,
                                std::span<const std::byte, 32> transcript);

// XChaCha20-Poly1305 (IETF) with a nonce made of `sequence` (a key never sees a sequence
// twice: the receiver refuses anything but the next one). Encrypts `plain` into `cipher` (of
// the same size; the same memory is allowed) and writes the tag; `ad` is authenticated too.
void channel_seal(const ChannelKey& key, std::uint64_t sequence, std::span<const std::byte> ad,
                  std::span<const std::byte> plain, std::byte* cipher, ChannelTag& tag);
// Checks the tag over `ad` and `data` and only then decrypts `data` in place. False when
// they are not what the holder of the key sealed; `data` is then zeroed, so nothing forged
// can be used by mistake.
bool channel_open(const ChannelKey& key, std::uint64_t sequence, std::span<const std::byte> ad,
                  std::span<std::byte> data, std::span<const std::byte, kChannelTagSize> tag);

}  // namespace tessera::net
