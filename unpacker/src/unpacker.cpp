#include "tessera/unpacker/unpacker.h"

#include <algorithm>
#include <cstdio>

namespace tessera::unpacker {

bool Reader::fail(const std::string& why) {
  if (error_.empty()) error_ = std::string(name_) + ": " + why;
  return false;
}

bool Reader::need(std::uint64_t n, const char* what) {
  if (static_cast<std::uint64_t>(end_ - p_) < n)
    return fail(std::string("command ends before ") + what);
  return true;
}

bool Reader::raw_array(const void** out, std::uint64_t expected, const char* what) {
  std::uint64_t n = 0;
  if (!get(n)) return false;
  if (n == codec::kNullArray) {
    *out = nullptr;
    return true;
  }
  if (expected >= codec::kTooBig) {
    return fail(std::string("array ") + what + " would be larger than the " +
                std::to_string(codec::kMaxArrayBytes) + "-byte limit by its other operands");
  }
  if (n != expected) {
    return fail(std::string("array ") + what + " declares " + std::to_string(n) +
                " bytes, its other operands say " + std::to_string(expected));
  }
  if (!need(codec::pad8(n), "the end of an array")) return false;
  *out = p_;
  p_ += codec::pad8(n);
  return true;
}

bool Reader::raw_string(const void** out, const char* what) {
  std::uint64_t n = 0;
  if (!get(n)) return false;
  if (n == codec::kNullArray) {
    *out = nullptr;
    return true;
  }
  if (n == 0 || !need(codec::pad8(n), "the end of a string"))
    return fail(std::string("string ") + what + " has a bad length");
  if (p_[n - 1] != std::byte{0}) return fail(std::string("string ") + what + " is not terminated");
  *out = p_;
  p_ += codec::pad8(n);
  return true;
}

ReplyWriter::ReplyWriter(ReplySink& sink, std::uint64_t request_id) : sink_(sink) {
  append(&request_id, 8);
}

void ReplyWriter::append(const void* p, std::size_t n) {
  if (n == 0) return;
  std::size_t old = buf_.size();
  buf_.resize(old + n);
  std::memcpy(buf_.data() + old, p, n);
}

void ReplyWriter::raw_output(const void* p, std::uint64_t bytes) {
  append(&bytes, 8);
  append(p, bytes);
  buf_.resize(codec::pad8(buf_.size()));
}

void ReplyWriter::send() {
  sink_.send_reply(buf_);
}

void register_protocol_decoders(Unpacker& u);

Unpacker::Unpacker() : decoders_(kGeneratedDecoders, kGeneratedDecoders + kCommandCount) {
  // Opcodes are dense (1, 2, 3, ...): a direct table keeps the lookup off the per-command cost.
  std::uint32_t max = 0;
  for (const CommandInfo& c : kCommands) max = std::max(max, c.opcode);
  by_opcode_.assign(max + 1, -1);
  for (std::size_t i = 0; i < kCommandCount; ++i)
    by_opcode_[kCommands[i].opcode] = static_cast<int>(i);
  // Tessera's own stand-ins for pointer-carrying GL calls are part of the protocol: every
  // decoder has them.
  register_protocol_decoders(*this);
}

bool Unpacker::decode(std::span<const std::byte> payload, const DispatchTable& table,
                      ReplySink& reply, std::string* error) {
  const std::byte* base = payload.data();
  std::size_t at = 0;
  std::uint64_t index = 0;
  auto where = [&] {
    return "command " + std::to_string(index) + " at byte " + std::to_string(at) + ": ";
  };
  while (at < payload.size()) {
    if (payload.size() - at < 8) {
      *error = where() + std::to_string(payload.size() - at) + " bytes left, less than a header";
      return false;
    }
    std::uint32_t opcode, length;
    std::memcpy(&opcode, base + at, 4);
    std::memcpy(&length, base + at + 4, 4);
    if (length < 8 || (length & 7) || length > payload.size() - at) {
      *error = where() + "opcode " + std::to_string(opcode) + " has length " +
               std::to_string(length) + " (" + std::to_string(payload.size() - at) +
               " bytes left; lengths are multiples of 8, at least 8)";
      return false;
    }
    int slot = opcode < by_opcode_.size() ? by_opcode_[opcode] : -1;
    if (slot < 0) {
      *error = where() + "unknown opcode " + std::to_string(opcode);
      return false;
    }
    DecodeFn fn = decoders_[slot];
    if (!fn) {
      *error =
          where() + kCommands[slot].name + " cannot be decoded (" + kUndecodableReasons[slot] + ")";
      return false;
    }
    Reader r(base, base + at + 8, base + at + length, kCommands[slot].name);
    if (!fn(r, table, reply)) {
      *error = where() + r.error();
      return false;
    }
    ++decoded_;
    ++index;
    at += length;
  }
  return true;
}

}  // namespace tessera::unpacker
