#pragma once

// An in-memory byte stream for the fuzz targets: reads give the fuzzer's bytes in pieces of
// varying size (so that headers and payloads arrive split, as over a socket), writes are
// dropped, and the end of the input is the end of the stream. Nothing blocks.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "tessera/net/transport.h"

namespace tessera::fuzz {

class MemoryTransport final : public net::Transport {
 public:
  MemoryTransport(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  net::TransportKind kind() const override { return net::TransportKind::kUnix; }
  std::string peer() const override { return "fuzz"; }
  bool is_local() const override { return true; }
  net::Status write(std::span<const std::span<const std::byte>>) override {
    return closed_ ? net::Status::closed() : net::Status::ok();
  }
  net::Status read_some(std::span<std::byte> buffer, net::Deadline, std::size_t& got) override {
    got = 0;
    if (closed_) return net::Status::closed();
    if (at_ == size_) return net::Status::end_of_stream();
    // Piece sizes from the position, not from the input: the same bytes split the same way.
    std::size_t piece = 1 + (at_ * 2654435761u >> 7) % 61;
    if ((at_ & 3) == 0) piece = buffer.size();
    got = std::min({buffer.size(), size_ - at_, piece});
    std::memcpy(buffer.data(), data_ + at_, got);
    at_ += got;
    return net::Status::ok();
  }
  void shutdown() override { closed_ = true; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
  bool closed_ = false;
};

}  // namespace tessera::fuzz
