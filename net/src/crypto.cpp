#include "tessera/net/crypto.h"

#include <sodium.h>

#include <cstring>
#include <string_view>

#include "le.h"

namespace tessera::net {

namespace {

static_assert(sizeof(crypto_hash_sha256_state) <= sizeof(std::array<std::byte, 128>));
static_assert(alignof(crypto_hash_sha256_state) <= 16);
static_assert(sizeof(crypto_generichash_state) <= sizeof(std::array<std::byte, 448>));
static_assert(alignof(crypto_generichash_state) <= 64);
static_assert(crypto_aead_xchacha20poly1305_ietf_KEYBYTES == kChannelKeySize);
static_assert(crypto_aead_xchacha20poly1305_ietf_ABYTES == kChannelTagSize);
static_assert(crypto_auth_hmacsha256_BYTES == std::tuple_size_v<Sha256Digest>);

// sodium_init() picks the fastest implementations for this CPU and opens the random source;
// calling it again is harmless, but a function-local static does it once, thread-safely.
bool sodium_ready() {
  static const bool ready = sodium_init() >= 0;
  return ready;
}

// An empty span's data() may be null, and libsodium declares its pointers non-null (UBSan
// holds it to that, whatever the length): an empty input points at a byte of its own, which
// a length of 0 never reads or writes.
unsigned char g_empty[1];
const unsigned char* u8(const std::byte* p) {
  return p ? reinterpret_cast<const unsigned char*>(p) : g_empty;
}
unsigned char* u8(std::byte* p) {
  return p ? reinterpret_cast<unsigned char*>(p) : g_empty;
}

crypto_hash_sha256_state* sha_state(std::array<std::byte, 128>& s) {
  return reinterpret_cast<crypto_hash_sha256_state*>(s.data());
}
crypto_generichash_state* blake_state(std::array<std::byte, 448>& s) {
  return reinterpret_cast<crypto_generichash_state*>(s.data());
}

std::array<unsigned char, crypto_aead_xchacha20poly1305_ietf_NPUBBYTES> nonce_of(
    std::uint64_t sequence) {
  std::array<unsigned char, crypto_aead_xchacha20poly1305_ietf_NPUBBYTES> nonce{};
  le::store<std::uint64_t>(reinterpret_cast<std::byte*>(nonce.data()), sequence);
  return nonce;
}

std::span<const std::byte> bytes_of(std::string_view s) {
  return std::as_bytes(std::span(s.data(), s.size()));
}

}  // namespace

Sha256::Sha256() {
  (void)sodium_ready();
  crypto_hash_sha256_init(sha_state(state_));
}

Sha256::~Sha256() {
  wipe(state_);
}

void Sha256::update(std::span<const std::byte> data) {
  crypto_hash_sha256_update(sha_state(state_), u8(data.data()), data.size());
}

Sha256Digest Sha256::finish() {
  Sha256Digest out;
  crypto_hash_sha256_final(sha_state(state_), u8(out.data()));
  return out;
}

Sha256Digest sha256(std::span<const std::byte> data) {
  (void)sodium_ready();
  Sha256Digest out;
  crypto_hash_sha256(u8(out.data()), u8(data.data()), data.size());
  return out;
}

Sha256Digest hmac_sha256(std::span<const std::byte> key, std::span<const std::byte> data) {
  (void)sodium_ready();
  // The _init form: crypto_auth_hmacsha256() itself takes 32-byte keys only, and a secret
  // file is whatever length its owner made it.
  crypto_auth_hmacsha256_state state;
  crypto_auth_hmacsha256_init(&state, u8(key.data()), key.size());
  crypto_auth_hmacsha256_update(&state, u8(data.data()), data.size());
  Sha256Digest out;
  crypto_auth_hmacsha256_final(&state, u8(out.data()));
  sodium_memzero(&state, sizeof state);
  return out;
}

bool constant_time_equal(std::span<const std::byte> a, std::span<const std::byte> b) {
  if (a.size() != b.size()) return false;
  if (a.empty()) return true;
  return sodium_memcmp(a.data(), b.data(), a.size()) == 0;
}

Status random_bytes(std::span<std::byte> out) {
  if (!sodium_ready()) return Status::error("libsodium could not be initialised");
  randombytes_buf(out.data(), out.size());
  return Status::ok();
}

void wipe(std::span<std::byte> bytes) {
  sodium_memzero(bytes.data(), bytes.size());
}

ChannelKeys::~ChannelKeys() {
  wipe(client_to_server);
  wipe(server_to_client);
}

Transcript::Transcript() {
  (void)sodium_ready();
  crypto_generichash_init(blake_state(state_), nullptr, 0, 32);
}

void Transcript::add(std::span<const std::byte> payload) {
  std::byte length[8];
  le::store<std::uint64_t>(length, payload.size());
  crypto_generichash_update(blake_state(state_), u8(length), sizeof length);
  crypto_generichash_update(blake_state(state_), u8(payload.data()), payload.size());
}

std::array<std::byte, 32> Transcript::finish() {
  std::array<std::byte, 32> out;
  crypto_generichash_final(blake_state(state_), u8(out.data()), out.size());
  return out;
}

ChannelKeys derive_channel_keys(std::span<const std::byte> secret,
                                std::span<const std::byte, 32> transcript) {
  (void)sodium_ready();
  // The secret may be up to 64 KiB and BLAKE2b takes keys of at most 64 bytes: its digest,
  // under a label of its own, is the key of the two derivations.
  std::array<std::byte, 32> master;
  crypto_generichash_state state;
  crypto_generichash_init(&state, nullptr, 0, master.size());
  auto label = bytes_of("tessera channel secret 1");
  crypto_generichash_update(&state, u8(label.data()), label.size());
  crypto_generichash_update(&state, u8(secret.data()), secret.size());
  crypto_generichash_final(&state, u8(master.data()), master.size());

  ChannelKeys keys;
  auto derive = [&](std::string_view direction, ChannelKey& out) {
    crypto_generichash_state s;
    crypto_generichash_init(&s, u8(master.data()), master.size(), out.size());
    auto d = bytes_of(direction);
    crypto_generichash_update(&s, u8(d.data()), d.size());
    crypto_generichash_update(&s, u8(transcript.data()), transcript.size());
    crypto_generichash_final(&s, u8(out.data()), out.size());
  };
  // Labels of the same length: the two inputs differ in the label alone.
  derive("tessera client->server", keys.client_to_server);
  derive("tessera server->client", keys.server_to_client);
  wipe(master);
  sodium_memzero(&state, sizeof state);
  return keys;
}

void channel_seal(const ChannelKey& key, std::uint64_t sequence, std::span<const std::byte> ad,
                  std::span<const std::byte> plain, std::byte* cipher, ChannelTag& tag) {
  auto nonce = nonce_of(sequence);
  crypto_aead_xchacha20poly1305_ietf_encrypt_detached(
      u8(cipher), u8(tag.data()), nullptr, u8(plain.data()), plain.size(), u8(ad.data()), ad.size(),
      nullptr, nonce.data(), u8(key.data()));
}

bool channel_open(const ChannelKey& key, std::uint64_t sequence, std::span<const std::byte> ad,
                  std::span<std::byte> data, std::span<const std::byte, kChannelTagSize> tag) {
  auto nonce = nonce_of(sequence);
  return crypto_aead_xchacha20poly1305_ietf_decrypt_detached(
             u8(data.data()), nullptr, u8(data.data()), data.size(), u8(tag.data()), u8(ad.data()),
             ad.size(), nonce.data(), u8(key.data())) == 0;
}

}  // namespace tessera::net
