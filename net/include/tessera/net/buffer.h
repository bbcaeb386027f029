#pragma once

#include <cstddef>
#include <memory>
#include <span>

namespace tessera::net {

// A growable byte buffer whose new bytes are left uninitialized. std::vector<std::byte>
// zero-fills on every resize, which for a 64 MiB payload costs about as much as receiving
// it over loopback. The data is aligned to at least 16 bytes (operator new), so command
// buffers decoded in place can rely on 8-byte alignment.
class Buffer {
 public:
  Buffer() = default;
  explicit Buffer(std::span<const std::byte> bytes) { assign(bytes); }
  Buffer(Buffer&&) noexcept = default;
  Buffer& operator=(Buffer&&) noexcept = default;
  Buffer(const Buffer& other) { assign(other.span()); }
  Buffer& operator=(const Buffer& other) {
    if (this != &other) assign(other.span());
    return *this;
  }

  std::byte* data() { return data_.get(); }
  const std::byte* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  std::span<std::byte> span() { return {data_.get(), size_}; }
  std::span<const std::byte> span() const { return {data_.get(), size_}; }

  // Keeps the first min(size(), n) bytes; bytes past the old size are uninitialized.
  void resize(std::size_t n) {
    reserve(n);
    size_ = n;
  }
  // Like resize, but without keeping the contents: no copy when the buffer must grow.
  void resize_discarding(std::size_t n) {
    if (n > capacity_) {
      data_ = allocate(n);
      capacity_ = n;
    }
    size_ = n;
  }
  void reserve(std::size_t n);
  void clear() { size_ = 0; }
  // `bytes` must not point into this buffer.
  void assign(std::span<const std::byte> bytes);
  void append(std::span<const std::byte> bytes);
  // Gives the memory back; clear() keeps it for the next message.
  void release() {
    data_.reset();
    size_ = capacity_ = 0;
  }

 private:
  // Uninitialized memory; a large block is backed by huge pages where the system allows it,
  // so that the first payload into it takes a few page faults rather than one per 4 KiB.
  static std::unique_ptr<std::byte[]> allocate(std::size_t n);
  std::unique_ptr<std::byte[]> data_;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
};

}  // namespace tessera::net
