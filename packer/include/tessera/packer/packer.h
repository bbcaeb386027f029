#pragma once

// The encoder: commands go into a buffer that is flushed to a Sink when full, at sync points,
// and before a large array is sent straight from the program's memory (no copy).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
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
  // It points into itself (cur_, the drop area): never copied or moved.
  Packer(const Packer&) = delete;
  Packer& operator=(const Packer&) = delete;

  // begin, put and end are the whole cost of an immediate-mode call on the client, so they
  // are forced inline and keep the common case to a few instructions: one bounds check per
  // command, typed stores, and no per-operand test. Everything else is in the _slow paths.

  // Starts a command of at most `max_bytes` bytes (header and padding included). The common
  // case, room in the buffer, stays inline; the rest is begin_slow. (The buffer is never
  // larger than codec::kMaxArrayBytes, so this one test also catches a command too large to
  // send.)
  [[gnu::always_inline]] void begin(std::uint32_t opcode, std::uint64_t max_bytes) {
    if (max_bytes > static_cast<std::uint64_t>(end_ - cur_)) [[unlikely]] {
      begin_slow(opcode, max_bytes);
      return;
    }
    cmd_ = cur_;
    store<std::uint64_t>(cur_, opcode);  // the length half is patched by end()
    cur_ += 8;
  }
  template <class T>
  [[gnu::always_inline]] void put(T v) {
    if constexpr (codec::cell_size<T>() == 8) {
      std::uint64_t u;
      std::memcpy(&u, &v, 8);
      align8();
      store<std::uint64_t>(cur_, u);
      cur_ += 8;
    } else if constexpr (std::is_floating_point_v<T>) {
      store<float>(cur_, v);
      cur_ += 4;
    } else {
      std::uint32_t u = std::is_signed_v<T>
                            ? static_cast<std::uint32_t>(static_cast<std::int32_t>(v))
                            : static_cast<std::uint32_t>(v);
      store<std::uint32_t>(cur_, u);
      cur_ += 4;
    }
  }
  // An input array of `bytes` bytes (a NULL pointer travels as a NULL array).
  void array(const void* p, std::uint64_t bytes);
  [[gnu::always_inline]] void end() {
    if (slow_) [[unlikely]] {
      end_slow();
      return;
    }
    align8();
    store<std::uint32_t>(cmd_ + 4, static_cast<std::uint32_t>(cur_ - cmd_));
    ++commands_;
    if (cur_ >= flush_at_) [[unlikely]]
      flush();
  }

  // Sends what is buffered.
  void flush();
  bool empty() const { return cur_ == base_; }
  std::uint64_t commands() const { return commands_; }
  // Opcode of the command refused last (too large), for tests.
  std::uint32_t last_refused() const { return last_refused_; }

 private:
  // Bytes after the usable buffer: align8() stores a whole zero cell, so it may write up to 4
  // bytes past a command that ends exactly at the end of its bound.
  static constexpr std::size_t kSlack = 8;
  // Where a dropped command's scalars go: no command has anywhere near this many operands,
  // and its arrays are never written (array() checks drop_).
  static constexpr std::size_t kDropArea = 4096;

  // A store of the operand's own type rather than a byte copy: a byte store may alias the
  // packer's fields, so after each one the compiler would reload cur_ from memory. The
  // buffer is an array of std::byte, whose storage may hold objects of any type (C++20
  // implicit object creation), and every cell is aligned to its size.
  template <class T>
  [[gnu::always_inline]] static void store(std::byte* p, T v) {
    *reinterpret_cast<T*>(p) = v;
  }
  // Operands are 4-byte cells, so a command is at most 4 bytes off its 8-byte alignment: a
  // zero cell and a round-up pad it without a branch.
  [[gnu::always_inline]] void align8() {
    store<std::uint32_t>(cur_, 0);
    cur_ = base_ + ((cur_ - base_ + 7) & ~std::ptrdiff_t{7});
  }
  void begin_slow(std::uint32_t opcode, std::uint64_t max_bytes);
  // Drops the command being written (`bytes` long, or codec::kTooBig): the buffer goes back
  // to `resume`.
  void drop(std::uint32_t opcode, std::uint64_t bytes, std::byte* resume);
  void end_slow();
  // Makes the buffer hold at least `size` usable bytes; it must be empty.
  void allocate(std::size_t size);

  Sink& sink_;
  std::unique_ptr<std::byte[]> buf_;
  std::byte* base_ = nullptr;      // buf_.get()
  std::byte* cur_ = nullptr;       // where the next operand goes
  std::byte* end_ = nullptr;       // end of the usable buffer (kSlack bytes follow)
  std::byte* flush_at_ = nullptr;  // base_ + capacity_: a full buffer leaves at end()
  std::byte* cmd_ = nullptr;       // start of the command being written
  std::size_t capacity_;
  std::size_t direct_threshold_;
  bool slow_ = false;  // end() must take end_slow: the command is dropped or has a direct array
  bool drop_ = false;
  std::byte* drop_resume_ = nullptr;  // where cur_ goes back to after a dropped command
  std::uint32_t opcode_ = 0;
  std::uint32_t last_refused_ = 0;
  std::uint64_t commands_ = 0;
  // A large array waiting to go out as the second part of the payload ending this command.
  const void* direct_ = nullptr;
  std::uint64_t direct_bytes_ = 0;
  std::size_t direct_split_ = 0;  // buffer offset where the direct array belongs
  alignas(8) std::byte drop_area_[kDropArea + kSlack];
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
