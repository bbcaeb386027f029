#pragma once

// Size arithmetic shared by the encoder and the decoder, so both compute every length the
// same way (docs/wire-format.md).

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace tessera::codec {

// Byte count marking a NULL array.
inline constexpr std::uint64_t kNullArray = ~std::uint64_t{0};
// Largest array or output one command may carry; larger is refused, never allocated.
inline constexpr std::uint64_t kMaxArrayBytes = std::uint64_t{1} << 30;
// What byte_count returns when the size is over kMaxArrayBytes or overflows.
inline constexpr std::uint64_t kTooBig = kMaxArrayBytes + 1;

// A count parameter as a number of elements: a negative count is zero elements (GL itself
// then raises GL_INVALID_VALUE on the server).
template <class T>
constexpr std::uint64_t elems(T n) {
  if constexpr (std::is_signed_v<T>) {
    return n < 0 ? 0 : static_cast<std::uint64_t>(n);
  } else {
    return static_cast<std::uint64_t>(n);
  }
}

// A string given with its length (KHR_debug's labels and messages): the client sends the
// length it counted for a negative one (NUL-terminated), so a negative length on the wire
// is malformed, never a string for GL to measure in the server's buffer.
template <class T>
constexpr std::uint64_t counted_chars(T n) {
  return n < 0 ? kTooBig : static_cast<std::uint64_t>(n);
}

constexpr std::uint64_t byte_count(std::uint64_t count, std::uint64_t elem) {
  if (elem != 0 && count > kMaxArrayBytes / elem) return kTooBig;
  return count * elem;
}

constexpr std::uint64_t pad8(std::uint64_t n) {
  return (n + 7) & ~std::uint64_t{7};
}

// Wire bytes of an array operand: its 8-byte count and its padded bytes.
constexpr std::uint64_t array_cell(std::uint64_t bytes) {
  return 8 + (bytes >= kTooBig ? 0 : pad8(bytes));
}

inline std::uint64_t string_bytes(const char* s) {
  return s ? std::strlen(s) + 1 : 0;
}

// Size of a scalar's cell: 8 for 8-byte types, 4 for everything smaller.
template <class T>
constexpr std::size_t cell_size() {
  return sizeof(T) == 8 ? 8 : 4;
}

// glCallLists: n names of `type` (GL_BYTE ... GL_4_BYTES); 0 for a type GL refuses anyway.
constexpr std::uint64_t call_lists_bytes(std::int32_t n, std::uint32_t type) {
  std::uint64_t size = 0;
  switch (type) {
    case 0x1400:  // GL_BYTE
    case 0x1401:  // GL_UNSIGNED_BYTE
      size = 1;
      break;
    case 0x1402:  // GL_SHORT
    case 0x1403:  // GL_UNSIGNED_SHORT
    case 0x1407:  // GL_2_BYTES
      size = 2;
      break;
    case 0x1408:  // GL_3_BYTES
      size = 3;
      break;
    case 0x1404:  // GL_INT
    case 0x1405:  // GL_UNSIGNED_INT
    case 0x1406:  // GL_FLOAT
    case 0x1409:  // GL_4_BYTES
      size = 4;
      break;
  }
  return byte_count(elems(n), size);
}

// glChromiumParametervCR and its getter: count values of `type` (the GL scalar types).
constexpr std::uint64_t typed_values_bytes(std::int32_t count, std::uint32_t type) {
  if (type == 0x140A) return byte_count(elems(count), 8);  // GL_DOUBLE
  return call_lists_bytes(count, type);
}

// glClearBuffer{f,i,ui}v: four values for GL_COLOR, one for GL_DEPTH and GL_STENCIL; an
// unknown buffer is GL's error and reads nothing.
constexpr std::uint64_t clear_buffer_values(std::uint32_t buffer) {
  if (buffer == 0x1800) return 4;                      // GL_COLOR
  if (buffer == 0x1801 || buffer == 0x1802) return 1;  // GL_DEPTH, GL_STENCIL
  return 0;
}

// crGetPixelMapValues: `count` values of `type` (GL_UNSIGNED_SHORT: 2 bytes, else 4) as
// 32-bit words, rounded up.
constexpr std::uint64_t pixel_map_words(std::int32_t count, std::uint32_t type) {
  std::uint64_t n = elems(count);
  return type == 0x1403 ? (n + 1) / 2 : n;
}

// Values per control point of an evaluator map target (GL_MAP1_* 0x0D90-0x0D98, GL_MAP2_*
// 0x0DB0-0x0DB8); 0 for a target GL refuses.
constexpr std::uint64_t map_components(std::uint32_t target) {
  constexpr std::uint64_t kPerTarget[9] = {4, 1, 3, 1, 2, 3, 4, 3, 4};
  if (target >= 0x0D90 && target <= 0x0D98) return kPerTarget[target - 0x0D90];
  if (target >= 0x0DB0 && target <= 0x0DB8) return kPerTarget[target - 0x0DB0];
  return 0;
}

// glMap1*: the values GL reads, the last point's components after order - 1 strides. What
// GL refuses (a stride or order below 1, an unknown target) reads nothing.
constexpr std::uint64_t map1_values(std::uint32_t target, std::int32_t stride, std::int32_t order) {
  std::uint64_t k = map_components(target);
  if (!k || stride < std::int64_t(k) || order < 1 || order > 1024) return 0;
  return std::uint64_t(order - 1) * std::uint64_t(stride) + k;
}

// glMap2*: the last point of the uorder x vorder grid, each coordinate's stride apart.
constexpr std::uint64_t map2_values(std::uint32_t target, std::int32_t ustride, std::int32_t uorder,
                                    std::int32_t vstride, std::int32_t vorder) {
  std::uint64_t k = map_components(target);
  if (!k || ustride < std::int64_t(k) || vstride < std::int64_t(k) || uorder < 1 || vorder < 1 ||
      uorder > 1024 || vorder > 1024)
    return 0;
  return std::uint64_t(uorder - 1) * std::uint64_t(ustride) +
         std::uint64_t(vorder - 1) * std::uint64_t(vstride) + k;
}

}  // namespace tessera::codec
