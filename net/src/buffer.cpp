#include "tessera/net/buffer.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace tessera::net {

std::unique_ptr<std::byte[]> Buffer::allocate(std::size_t n) {
  auto p = std::make_unique_for_overwrite<std::byte[]>(n);
  // A received 16 MiB texture otherwise takes 4096 page faults the first time, which in a
  // virtual machine cost as much as receiving it. Transparent huge pages are only a request
  // (refused, or not enabled, the memory is simply in small pages); the whole 2 MiB pages
  // inside the block are the ones that can be huge.
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  if (n >= 2 * kHuge) {
    auto begin = (reinterpret_cast<std::uintptr_t>(p.get()) + kHuge - 1) & ~(kHuge - 1);
    auto end = (reinterpret_cast<std::uintptr_t>(p.get()) + n) & ~(kHuge - 1);
    if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  }
  return p;
}

void Buffer::reserve(std::size_t n) {
  if (n <= capacity_) return;
  // Growing by half at least keeps append() amortized without doubling the memory of a
  // buffer that is resized once to a large payload.
  std::size_t grown = std::max(n, capacity_ + capacity_ / 2);
  auto fresh = allocate(grown);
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
