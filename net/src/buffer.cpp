#include "tessera/net/buffer.h"

#include <algorithm>
#include <cstring>

namespace tessera::net {

void Buffer::reserve(std::size_t n) {
  if (n <= capacity_) return;
  // Growing by half at least keeps append() amortized without doubling the memory of a
  // buffer that is resized once to a large payload.
  std::size_t grown = std::max(n, capacity_ + capacity_ / 2);
  auto fresh = std::make_unique_for_overwrite<std::byte[]>(grown);
  if (size_ != 0) std::memcpy(fresh.get(), data_.get(), size_);
  data_ = std::move(fresh);
  capacity_ = grown;
}

void Buffer::assign(std::span<const std::byte> bytes) {
  resize_discarding(bytes.size());
  if (!bytes.empty()) std::memcpy(data_.get(), bytes.data(), bytes.size());
}

void Buffer::append(std::span<const std::byte> bytes) {
  if (bytes.empty()) return;
  std::size_t old = size_;
  resize(old + bytes.size());
  std::memcpy(data_.get() + old, bytes.data(), bytes.size());
}

}  // namespace tessera::net
