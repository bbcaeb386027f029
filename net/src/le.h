#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

// Little-endian field access. The wire is little-endian and so is every machine Tessera
// runs on today, but the code must not depend on the second fact.
namespace tessera::net::le {

template <typename T>
inline T load(const std::byte* p) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    v |= static_cast<T>(static_cast<T>(std::to_integer<std::uint8_t>(p[i])) << (8 * i));
  }
  return v;
}

template <typename T>
inline void store(std::byte* p, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
  }
}

}  // namespace tessera::net::le
