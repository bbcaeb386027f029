#include "tessera/packer/packer.h"

#include <algorithm>
#include <array>

#include "tessera/log.h"

namespace tessera::packer {
namespace {
const std::array<std::byte, 8> kZeros{};
}

Packer::Packer(Sink& sink, std::size_t capacity, std::size_t direct_threshold)
    : sink_(sink),
      capacity_(std::clamp<std::size_t>(capacity, 64, codec::kMaxArrayBytes)),
      direct_threshold_(direct_threshold) {
  allocate(capacity_);
}

void Packer::allocate(std::size_t size) {
  // Uninitialized: every byte that is sent has been written, and zero-filling a buffer grown
  // for one large command would cost as much as sending it.
  buf_ = std::make_unique_for_overwrite<std::byte[]>(size + kSlack);
  base_ = cur_ = cmd_ = buf_.get();
  end_ = base_ + size;
  flush_at_ = base_ + std::min(size, capacity_);
}

void Packer::drop(std::uint32_t opcode, std::uint64_t bytes, std::byte* resume) {
  // Say so and send nothing rather than a command the server would have to refuse.
  log_error("opcode " + std::to_string(opcode) + ": command of " +
            (bytes >= codec::kTooBig ? "more than " + std::to_string(codec::kMaxArrayBytes)
                                     : std::to_string(bytes)) +
            " bytes is larger than the " + std::to_string(codec::kMaxArrayBytes) +
            "-byte limit; dropped");
  last_refused_ = opcode;
  // Its remaining scalars still arrive (put() does not test for a dropped command); they land
  // in the drop area and end() forgets them, with what it had written.
  slow_ = drop_ = true;
  drop_resume_ = resume;
  cur_ = cmd_ = drop_area_;
  direct_ = nullptr;
  direct_bytes_ = 0;
}

void Packer::begin_slow(std::uint32_t opcode, std::uint64_t max_bytes) {
  opcode_ = opcode;
  if (max_bytes > codec::kMaxArrayBytes) {
    drop(opcode, max_bytes, cur_);
    return;
  }
  // Arrays that go direct do not need buffer room, but the bound is cheap to honour: the
  // buffer is not initialized, so growing it costs no more than the pages the command uses.
  std::size_t need = static_cast<std::size_t>(max_bytes);
  if (need > static_cast<std::size_t>(end_ - cur_)) {
    flush();
    if (need > static_cast<std::size_t>(end_ - base_)) allocate(need);
  }
  cmd_ = cur_;
  store<std::uint64_t>(cur_, opcode);
  cur_ += 8;
}

void Packer::array(const void* p, std::uint64_t bytes) {
  if (drop_) return;
  if (!p) {
    put<std::uint64_t>(codec::kNullArray);
    return;
  }
  // The bound given to begin() counts an array too large to size (codec::kTooBig) as an
  // empty cell, so such an array is only seen here.
  if (bytes > codec::kMaxArrayBytes) {
    std::uint32_t opcode;
    std::memcpy(&opcode, cmd_, 4);
    drop(opcode, bytes, cmd_);
    return;
  }
  put<std::uint64_t>(bytes);
  if (bytes >= direct_threshold_ && !direct_) {
    direct_ = p;
    direct_bytes_ = bytes;
    direct_split_ = static_cast<std::size_t>(cur_ - base_);
    slow_ = true;
    return;
  }
  std::memcpy(cur_, p, bytes);
  cur_ += bytes;
  // An array's length is any number of bytes: pad it to 8 in full.
  while ((cur_ - base_) & 7) *cur_++ = std::byte{0};
}

void Packer::end_slow() {
  slow_ = false;
  if (drop_) {
    drop_ = false;
    cur_ = drop_resume_;
    cmd_ = cur_;
    return;
  }
  align8();
  std::uint64_t len =
      static_cast<std::uint64_t>(cur_ - cmd_) + (direct_ ? codec::pad8(direct_bytes_) : 0);
  store<std::uint32_t>(cmd_ + 4, static_cast<std::uint32_t>(len));
  ++commands_;
  if (!direct_) {
    if (cur_ >= flush_at_) flush();
    return;
  }
  // The direct array goes out from the program's memory between the operands before it and
  // those after it, so the whole payload must leave now, while that memory is valid. Its
  // padding is a separate part: the buffer stays 8-aligned on both sides of it.
  const std::size_t used = static_cast<std::size_t>(cur_ - base_);
  const std::span<const std::byte> parts[] = {
      {base_, direct_split_},
      {static_cast<const std::byte*>(direct_), static_cast<std::size_t>(direct_bytes_)},
      {kZeros.data(), static_cast<std::size_t>(codec::pad8(direct_bytes_) - direct_bytes_)},
      {base_ + direct_split_, used - direct_split_},
  };
  sink_.send_commands(parts);
  cur_ = cmd_ = base_;
  direct_ = nullptr;
  direct_bytes_ = 0;
}

void Packer::flush() {
  if (cur_ == base_) return;
  const std::span<const std::byte> parts[] = {{base_, static_cast<std::size_t>(cur_ - base_)}};
  sink_.send_commands(parts);
  cur_ = cmd_ = base_;
}

ReplyReader::ReplyReader(std::span<const std::byte> payload, const char* command)
    : p_(payload), command_(command) {}

ReplyReader ReplyReader::none(const char* command) {
  ReplyReader r({}, command);
  r.quiet_ = true;
  return r;
}

bool ReplyReader::take(void* dst, std::size_t n) {
  if (quiet_) return false;
  if (!ok_ || at_ + n > p_.size()) {
    if (ok_) log_error(std::string(command_) + ": reply is shorter than its results");
    ok_ = false;
    return false;
  }
  std::memcpy(dst, p_.data() + at_, n);
  at_ += n;
  return true;
}

void ReplyReader::output(void* dst, std::uint64_t capacity) {
  if (quiet_) {
    if (dst && capacity < codec::kTooBig) std::memset(dst, 0, capacity);
    return;
  }
  std::uint64_t n = 0;
  if (!take(&n, 8)) return;
  if (n == codec::kNullArray) return;
  if (n > capacity || at_ + n > p_.size()) {
    log_error(std::string(command_) + ": reply output of " + std::to_string(n) +
              " bytes does not fit (room " + std::to_string(capacity) + ")");
    ok_ = false;
    return;
  }
  if (dst) std::memcpy(dst, p_.data() + at_, n);
  at_ += codec::pad8(n);
}

}  // namespace tessera::packer
