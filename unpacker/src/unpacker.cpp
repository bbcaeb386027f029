#include "tessera/unpacker/unpacker.h"

#include <algorithm>
#include <cstdio>

namespace tessera::unpacker {

bool Reader::fail(const std::string& why) {
  if (error_.empty()) error_ = std::string(name_) + ": " + why;
  return false;
}

bool Reader::gl_error(std::uint32_t code, const std::string& why) {
  if (!errors_) return fail(why);
  if (std::find(errors_->pending.begin(), errors_->pending.end(), code) == errors_->pending.end())
    errors_->pending.push_back(code);
  // A program that repeats the call every frame must not fill the log: the first few of a
  // stream are logged, then one line says the rest are not.
  ++errors_->raised;
  if (errors_->raised <= 16)
    errors_->messages.push_back("GL error: " + std::string(name_) + ": " + why);
  if (errors_->raised == 16) errors_->messages.push_back("further GL errors are not logged");
  return true;
}

void Reader::keep_gl_error(std::uint32_t code) {
  if (!errors_) return;
  if (std::find(errors_->pending.begin(), errors_->pending.end(), code) == errors_->pending.end())
    errors_->pending.push_back(code);
}

void Reader::short_of(const char* what) {
  fail(std::string("command ends before ") + what);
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

void ReplyWriter::no_output() {
  std::uint64_t none = codec::kNullArray;
  append(&none, 8);
}

void ReplyWriter::send() {
  sink_.send_reply(buf_);
}

void register_protocol_decoders(Unpacker& u);

Unpacker::Unpacker() {
  // Opcodes are dense (1, 2, 3, ...): a direct table keeps the lookup off the per-command cost.
  std::uint32_t max = 0;
  for (const CommandInfo& c : kCommands) max = std::max(max, c.opcode);
  by_opcode_.assign(max + 1, Entry{});
  slot_by_opcode_.assign(max + 1, -1);
  for (std::size_t i = 0; i < kCommandCount; ++i) {
    by_opcode_[kCommands[i].opcode] = Entry{kGeneratedDecoders[i], kCommands[i].name};
    slot_by_opcode_[kCommands[i].opcode] = static_cast<int>(i);
  }
  // Tessera's own stand-ins for pointer-carrying GL calls are part of the protocol: every
  // decoder has them.
  register_protocol_decoders(*this);
}

bool Unpacker::refuse(std::span<const std::byte> payload, std::size_t at, std::uint64_t index,
                      const Reader* r, std::string* error) {
  decoded_ += index;
  *error = "command " + std::to_string(index) + " at byte " + std::to_string(at) + ": ";
  if (r) {
    *error += r->error();
    return false;
  }
  const std::size_t left = payload.size() - at;
  if (left < 8) {
    *error += std::to_string(left) + " bytes left, less than a header";
    return false;
  }
  std::uint32_t opcode, length;
  std::memcpy(&opcode, payload.data() + at, 4);
  std::memcpy(&length, payload.data() + at + 4, 4);
  if (!length_ok(length, left)) {
    *error += "opcode " + std::to_string(opcode) + " has length " + std::to_string(length) + " (" +
              std::to_string(left) + " bytes left; lengths are multiples of 8, at least 8)";
    return false;
  }
  int slot = opcode < slot_by_opcode_.size() ? slot_by_opcode_[opcode] : -1;
  if (slot < 0) {
    *error += "unknown opcode " + std::to_string(opcode);
  } else {
    *error += std::string(kCommands[slot].name) + " cannot be decoded (" +
              kUndecodableReasons[slot] + ")";
  }
  return false;
}

bool Unpacker::decode(std::span<const std::byte> payload, const DispatchTable& table,
                      ReplySink& reply, std::string* error) {
  // The loop keeps to what fits in callee-saved registers across the decoder call (the
  // cursor, the end, the count, this, table, reply); everything for an error message is
  // worked out again by refuse(), off the hot path.
  const std::byte* const base = payload.data();
  const std::byte* const end = base + payload.size();
  const std::byte* p = base;
  Reader r(base, base, base, nullptr);
  r.errors_ = &errors_;
  // The count lives in a local until the end: the decoders are opaque calls, so a member
  // would be stored and reloaded around every one of them.
  std::uint64_t index = 0;
  while (p != end) {
    const std::size_t left = static_cast<std::size_t>(end - p);
    std::uint32_t opcode, length;
    if (left < 8) [[unlikely]]
      return refuse(payload, static_cast<std::size_t>(p - base), index, nullptr, error);
    std::memcpy(&opcode, p, 4);
    std::memcpy(&length, p + 4, 4);
    if (!length_ok(length, left) || opcode >= by_opcode_.size()) [[unlikely]]
      return refuse(payload, static_cast<std::size_t>(p - base), index, nullptr, error);
    const Entry& e = by_opcode_[opcode];
    if (!e.fn) [[unlikely]]
      return refuse(payload, static_cast<std::size_t>(p - base), index, nullptr, error);
    r.start(p + 8, p + length, e.name);
    if (!e.fn(r, table, reply)) [[unlikely]]
      return refuse(payload, static_cast<std::size_t>(p - base), index, &r, error);
    ++index;
    p += length;
  }
  decoded_ += index;
  return true;
}

}  // namespace tessera::unpacker
