#include "tessera/packer/packer.h"

#include <array>

#include "tessera/log.h"

namespace tessera::packer {
namespace {
const std::array<std::byte, 8> kZeros{};
}

Packer::Packer(Sink& sink, std::size_t capacity, std::size_t direct_threshold)
    : sink_(sink), capacity_(capacity), direct_threshold_(direct_threshold) {
  buf_.resize(capacity_);
}

void Packer::begin_slow(std::uint32_t opcode, std::uint64_t max_bytes) {
  opcode_ = opcode;
  drop_ = false;
  if (max_bytes > codec::kMaxArrayBytes) {
    // One of its arrays is over the limit: say so and send nothing rather than a command the
    // server would have to refuse.
    log_error("opcode " + std::to_string(opcode) + ": command of " + std::to_string(max_bytes) +
              " bytes is larger than the " + std::to_string(codec::kMaxArrayBytes) +
              "-byte limit; dropped");
    drop_ = true;
    last_refused_ = opcode;
    return;
  }
  // Arrays that go direct do not need buffer room, but the bound is cheap to honour.
  std::size_t need = static_cast<std::size_t>(max_bytes);
  if (used_ + need > buf_.size()) {
    flush();
    if (need > buf_.size()) buf_.resize(need);
  }
  cmd_start_ = used_;
  put<std::uint32_t>(opcode);
  put<std::uint32_t>(0);  // length, patched by end()
}

void Packer::array(const void* p, std::uint64_t bytes) {
  if (drop_) return;
  if (!p) {
    put<std::uint64_t>(codec::kNullArray);
    return;
  }
  put<std::uint64_t>(bytes);
  if (bytes >= direct_threshold_ && !direct_) {
    direct_ = p;
    direct_bytes_ = bytes;
    direct_split_ = used_;
    return;
  }
  std::memcpy(cur(), p, bytes);
  used_ += bytes;
  align8();
}

void Packer::end_slow() {
  if (drop_) {
    drop_ = false;
    used_ = cmd_start_;
    return;
  }
  align8();
  std::uint64_t len = used_ - cmd_start_ + (direct_ ? codec::pad8(direct_bytes_) : 0);
  std::uint32_t len32 = static_cast<std::uint32_t>(len);
  std::memcpy(buf_.data() + cmd_start_ + 4, &len32, 4);
  ++commands_;
  if (!direct_) {
    if (used_ >= capacity_) flush();
    return;
  }
  // The direct array goes out from the program's memory between the operands before it and
  // those after it, so the whole payload must leave now, while that memory is valid. Its
  // padding is a separate part: the buffer stays 8-aligned on both sides of it.
  const std::span<const std::byte> parts[] = {
      {buf_.data(), direct_split_},
      {static_cast<const std::byte*>(direct_), static_cast<std::size_t>(direct_bytes_)},
      {kZeros.data(), static_cast<std::size_t>(codec::pad8(direct_bytes_) - direct_bytes_)},
      {buf_.data() + direct_split_, used_ - direct_split_},
  };
  sink_.send_commands(parts);
  used_ = 0;
  direct_ = nullptr;
  direct_bytes_ = 0;
}

void Packer::flush() {
  if (used_ == 0) return;
  const std::span<const std::byte> parts[] = {{buf_.data(), used_}};
  sink_.send_commands(parts);
  used_ = 0;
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
