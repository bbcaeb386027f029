#pragma once

// The encoder: commands go into a buffer that is flushed to a Sink when full, at sync points,
// and before a large array is sent straight from the program's memory (no copy).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "tessera/packer/codec.h"

namespace tessera::packer {

// Where finished command buffers go (a connection, a file, a test). `parts` together form
// one COMMANDS payload; they are valid only during the call.
class Sink {
 public:
  virtual ~Sink() = default;
  virtual void send_commands(std::span<const std::span<const std::byte>> parts) = 0;
};

class Packer {
 public:
  // Arrays of at least `direct_threshold` bytes are not copied into the buffer: the buffer
  // is flushed with the array as a second part of the same payload.
  explicit Packer(Sink& sink, std::size_t capacity = 1 << 20,
                  std::size_t direct_threshold = 256 << 10);

  // Starts a command of at most `max_bytes` bytes (header included). The common case, room
  // in the buffer, stays inline; the rest is begin_slow.
  void begin(std::uint32_t opcode, std::uint64_t max_bytes) {
    if (max_bytes > buf_.size() - used_ || max_bytes > codec::kMaxArrayBytes) {
      begin_slow(opcode, max_bytes);
      return;
    }
    drop_ = false;
    cmd_start_ = used_;
    std::uint64_t header = opcode;  // the length half is patched by end()
    std::memcpy(cur(), &header, 8);
    used_ += 8;
  }
  template <class T>
  void put(T v) {
    if (drop_) return;
    if constexpr (codec::cell_size<T>() == 8) {
      align8();
      std::memcpy(cur(), &v, 8);
      used_ += 8;
    } else if constexpr (std::is_floating_point_v<T>) {
      std::memcpy(cur(), &v, 4);
      used_ += 4;
    } else {
      std::uint32_t u = std::is_signed_v<T>
                            ? static_cast<std::uint32_t>(static_cast<std::int32_t>(v))
                            : static_cast<std::uint32_t>(v);
      std::memcpy(cur(), &u, 4);
      used_ += 4;
    }
  }
  // An input array of `bytes` bytes (a NULL pointer travels as a NULL array).
  void array(const void* p, std::uint64_t bytes);
  void end() {
    if (drop_ || direct_) {
      end_slow();
      return;
    }
    align8();
    std::uint32_t len = static_cast<std::uint32_t>(used_ - cmd_start_);
    std::memcpy(buf_.data() + cmd_start_ + 4, &len, 4);
    ++commands_;
    if (used_ >= capacity_) flush();
  }

  // Sends what is buffered.
  void flush();
  bool empty() const { return used_ == 0; }
  std::uint64_t commands() const { return commands_; }
  // Opcode of the command refused last (too large), for tests.
  std::uint32_t last_refused() const { return last_refused_; }

 private:
  void begin_slow(std::uint32_t opcode, std::uint64_t max_bytes);
  void end_slow();
  std::byte* cur() { return buf_.data() + used_; }
  void align8() {
    while (used_ & 7) buf_[used_++] = std::byte{0};
  }
  Sink& sink_;
  std::vector<std::byte> buf_;
  std::size_t used_ = 0;
  std::size_t cmd_start_ = 0;
  std::size_t capacity_;
  std::size_t direct_threshold_;
  bool drop_ = false;
  std::uint32_t opcode_ = 0;
  std::uint32_t last_refused_ = 0;
  std::uint64_t commands_ = 0;
  // A large array waiting to go out as the second part of the payload ending this command.
  const void* direct_ = nullptr;
  std::uint64_t direct_bytes_ = 0;
  std::size_t direct_split_ = 0;  // buffer offset where the direct array belongs
};

// Reads a REPLY payload (after its request id) for the command that asked for it.
class ReplyReader {
 public:
  ReplyReader(std::span<const std::byte> payload, const char* command);
  // A reader with nothing to read, for streams without a server (recordings): every result
  // and output reads as zero, quietly.
  static ReplyReader none(const char* command);
  template <class T>
  void result(T& out) {
    std::uint64_t cell = 0;
    if (take(&cell, 8) || quiet_) std::memcpy(&out, &cell, sizeof(T) <= 8 ? sizeof(T) : 8);
  }
  // Copies an output of at most `capacity` bytes into dst.
  void output(void* dst, std::uint64_t capacity);
  bool ok() const { return ok_; }

 private:
  bool take(void* dst, std::size_t n);
  std::span<const std::byte> p_;
  std::size_t at_ = 0;
  const char* command_;
  bool ok_ = true;
  bool quiet_ = false;
};

}  // namespace tessera::packer
