#include <gtest/gtest.h>
#include <sodium.h>

#include <cstring>
#include <string>
#include <vector>

#include "tessera/net/crypto.h"
#include "test_util.h"

namespace tessera::net {
namespace {

using testing::bytes_of;

std::string hex(std::span<const std::byte> b) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::byte x : b) {
    s += digits[std::to_integer<int>(x) >> 4];
    s += digits[std::to_integer<int>(x) & 15];
  }
  return s;
}

std::vector<std::byte> repeat(int value, std::size_t n) {
  return std::vector<std::byte>(n, static_cast<std::byte>(value));
}

// FIPS 180-2 appendix B and the NIST example values.
TEST(Sha256, FipsVectors) {
  EXPECT_EQ(hex(sha256(bytes_of(""))),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(hex(sha256(bytes_of("abc"))),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(hex(sha256(bytes_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"))),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(hex(sha256(bytes_of("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmn"
                                "oijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu"))),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  std::string million(1000000, 'a');
  EXPECT_EQ(hex(sha256(bytes_of(million))),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PiecewiseEqualsWhole) {
  auto data = testing::random_payload(10007, 1);
  Sha256Digest whole = sha256(data);
  // Piece sizes that cross block boundaries every which way, and end in each padding case.
  for (std::size_t piece : {1u, 3u, 55u, 56u, 63u, 64u, 65u, 1000u}) {
    Sha256 h;
    for (std::size_t i = 0; i < data.size(); i += piece) {
      h.update(std::span(data).subspan(i, std::min(piece, data.size() - i)));
    }
    EXPECT_EQ(h.finish(), whole) << "piece " << piece;
  }
  for (std::size_t n : {55u, 56u, 57u, 63u, 64u, 119u, 120u}) {
    Sha256 h;
    h.update(std::span(data).first(n));
    EXPECT_EQ(h.finish(), sha256(std::span(data).first(n))) << n;
  }
}

// RFC 4231, test cases 1 to 7.
TEST(HmacSha256, Rfc4231) {
  EXPECT_EQ(hex(hmac_sha256(repeat(0x0b, 20), bytes_of("Hi There"))),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  EXPECT_EQ(hex(hmac_sha256(bytes_of("Jefe"), bytes_of("what do ya want for nothing?"))),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  EXPECT_EQ(hex(hmac_sha256(repeat(0xaa, 20), repeat(0xdd, 50))),
            "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe");
  std::vector<std::byte> key4;
  for (int i = 1; i <= 25; ++i) key4.push_back(static_cast<std::byte>(i));
  EXPECT_EQ(hex(hmac_sha256(key4, repeat(0xcd, 50))),
            "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b");
  // Case 5 is given truncated to 128 bits.
  EXPECT_EQ(hex(hmac_sha256(repeat(0x0c, 20), bytes_of("Test With Truncation"))).substr(0, 32),
            "a3b6167473100ee06e0c796c2955552b");
  EXPECT_EQ(hex(hmac_sha256(repeat(0xaa, 131),
                            bytes_of("Test Using Larger Than Block-Size Key - Hash Key First"))),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
  EXPECT_EQ(hex(hmac_sha256(repeat(0xaa, 131),
                            bytes_of("This is a test using a larger than block-size key and a "
                                     "larger than block-size data. The key needs to be hashed "
                                     "before being used by the HMAC algorithm."))),
            "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2");
}

TEST(HmacSha256, EmptyKeyIsAKey) {
  // No secret configured means the empty key, which must still give a fixed, proper MAC.
  EXPECT_EQ(hex(hmac_sha256({}, bytes_of(""))),
            "b613679a0814d9ec772f95d778c35fc5ff1697c493715653c6c712144292c5ad");
}

TEST(ConstantTimeEqual, Compares) {
  auto a = testing::random_payload(32, 5);
  auto b = a;
  EXPECT_TRUE(constant_time_equal(a, b));
  b[31] ^= std::byte{1};
  EXPECT_FALSE(constant_time_equal(a, b));
  EXPECT_FALSE(constant_time_equal(a, std::span(b).first(31)));
  EXPECT_TRUE(constant_time_equal({}, {}));
}

// RFC 2104's key rules, which a secret file of any length relies on: a key shorter than the
// 64-byte block is padded with zeros, a longer one is replaced by its SHA-256.
TEST(HmacSha256, KeyOfAnyLength) {
  std::vector<std::byte> short_key = repeat(0x61, 20);
  std::vector<std::byte> zero_padded = short_key;
  zero_padded.resize(64, std::byte{0});
  EXPECT_EQ(hmac_sha256(short_key, bytes_of("abc")), hmac_sha256(zero_padded, bytes_of("abc")));
  auto long_key = testing::random_payload(5000, 3);
  Sha256Digest hashed = sha256(long_key);
  EXPECT_EQ(hmac_sha256(long_key, bytes_of("abc")), hmac_sha256(hashed, bytes_of("abc")));
  EXPECT_NE(hmac_sha256(repeat(0x61, 64), bytes_of("x")),
            hmac_sha256(repeat(0x61, 65), bytes_of("x")));
}

TEST(RandomBytes, FillsAndDiffers) {
  std::array<std::byte, 32> a{}, b{};
  ASSERT_TRUE(random_bytes(a).is_ok());
  ASSERT_TRUE(random_bytes(b).is_ok());
  EXPECT_NE(a, b);
  EXPECT_NE(a, (std::array<std::byte, 32>{}));
}

// The derivation as docs/wire-format.md ("Encryption") states it, checked against Python's
// hashlib.blake2b: master = BLAKE2b-256("tessera channel secret 1" || secret), each key =
// BLAKE2b-256 keyed by master over the direction's label and the transcript digest.
TEST(Channel, KeysAsDocumented) {
  Transcript t;
  t.add(bytes_of("hello"));
  t.add({});
  std::vector<std::byte> ramp;
  for (int i = 0; i < 32; ++i) ramp.push_back(static_cast<std::byte>(i));
  t.add(ramp);
  auto digest = t.finish();
  EXPECT_EQ(hex(digest), "186f62b12cbaaaf8b05ea6b7890acfa2bfecb9e2ac95fe46975f355d3be38413");
  ChannelKeys keys = derive_channel_keys(bytes_of("tile-wall\n"), digest);
  EXPECT_EQ(hex(keys.client_to_server),
            "1fcc0aa322c1469152f9fdf4ed13ff4ba53c06c78fb2f4a37a0e28291248db7d");
  EXPECT_EQ(hex(keys.server_to_client),
            "8d595a3df1c3f4a096923047801f7e85f60a5b58c9a272dbf63c9a57281e0106");
  ChannelKeys other = derive_channel_keys(bytes_of("tile-wall"), digest);
  EXPECT_NE(other.client_to_server, keys.client_to_server);
}

ChannelKey test_key(std::uint32_t seed) {
  ChannelKey k;
  auto r = testing::random_payload(k.size(), seed);
  std::copy(r.begin(), r.end(), k.begin());
  return k;
}

TEST(Channel, SealOpenAndTheNonceAsDocumented) {
  ChannelKey key = test_key(7);
  auto ad = testing::random_payload(32, 8);
  auto plain = testing::random_payload(1000, 9);
  std::vector<std::byte> cipher(plain.size());
  ChannelTag tag;
  channel_seal(key, 5, ad, plain, cipher.data(), tag);
  EXPECT_NE(cipher, plain);

  // libsodium's own AEAD with the nonce the doc describes: the sequence, little-endian, in
  // the first 8 of 24 bytes.
  unsigned char nonce[24] = {5};
  std::vector<unsigned char> check(plain.size());
  ASSERT_EQ(crypto_aead_xchacha20poly1305_ietf_decrypt_detached(
                check.data(), nullptr, reinterpret_cast<const unsigned char*>(cipher.data()),
                cipher.size(), reinterpret_cast<const unsigned char*>(tag.data()),
                reinterpret_cast<const unsigned char*>(ad.data()), ad.size(), nonce,
                reinterpret_cast<const unsigned char*>(key.data())),
            0);
  EXPECT_EQ(std::memcmp(check.data(), plain.data(), plain.size()), 0);

  auto opened = cipher;
  ASSERT_TRUE(channel_open(key, 5, ad, opened, tag));
  EXPECT_EQ(opened, plain);

  // Another sequence, additional data, key, tag or ciphertext: refused, and zeroed.
  auto refused = [&](const ChannelKey& k, std::uint64_t seq, std::vector<std::byte> a,
                     std::vector<std::byte> c, ChannelTag t) {
    bool ok = channel_open(k, seq, a, c, t);
    return !ok && c == std::vector<std::byte>(c.size());
  };
  EXPECT_TRUE(refused(key, 6, ad, cipher, tag));
  auto ad2 = ad;
  ad2[6] ^= std::byte{1};
  EXPECT_TRUE(refused(key, 5, ad2, cipher, tag));
  EXPECT_TRUE(refused(test_key(70), 5, ad, cipher, tag));
  auto tag2 = tag;
  tag2[15] ^= std::byte{0x80};
  EXPECT_TRUE(refused(key, 5, ad, cipher, tag2));
  auto cipher2 = cipher;
  cipher2[999] ^= std::byte{4};
  EXPECT_TRUE(refused(key, 5, ad, cipher2, tag));
}

TEST(Channel, InPlaceAndEmpty) {
  ChannelKey key = test_key(11);
  auto ad = testing::random_payload(32, 12);
  auto data = testing::random_payload(100000, 13);
  auto plain = data;
  ChannelTag tag;
  channel_seal(key, 1, ad, data, data.data(), tag);
  EXPECT_NE(data, plain);
  ASSERT_TRUE(channel_open(key, 1, ad, data, tag));
  EXPECT_EQ(data, plain);

  // An empty payload still has a tag, which authenticates the header.
  channel_seal(key, 2, ad, {}, nullptr, tag);
  EXPECT_TRUE(channel_open(key, 2, ad, {}, tag));
  EXPECT_FALSE(channel_open(key, 3, ad, {}, tag));
}

}  // namespace
}  // namespace tessera::net
