#pragma once

// The decoder. It never trusts the peer: every opcode, length and count is checked against
// the message before use, and a failure is reported as a string naming the command and what
// was wrong. The caller drops that one client; nothing else is affected.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "tessera/dispatch/command_info.h"
#include "tessera/packer/codec.h"

namespace tessera::unpacker {

// Whether a GL_VERSION string is an OpenGL ES context's ("OpenGL ES 3.2 Mesa ...").
inline bool is_es_version(const char* version) {
  return version && std::strncmp(version, "OpenGL ES", 9) == 0;
}

// What a stream's commands raised that GL itself cannot: a command that decodes but that the
// stream cannot carry out (a draw from arrays the server does not have, an offset without a
// buffer bound) is skipped, and the program's glGetError reports `pending` first, as GL would
// report an error of its own. Only a stream that cannot be decoded ends a client.
struct StreamErrors {
  std::vector<std::uint32_t> pending;  // GL error codes, oldest first, each code once
  std::vector<std::string> messages;   // why, for the server's log
  std::uint64_t raised = 0;            // how many, logged or not
  // The display list this stream is compiling (list_decoders.cpp): its mode (0: none) and
  // whether the list is inside a glBegin of its own.
  std::uint32_t list_mode = 0;
  bool list_in_begin = false;
  bool reported_list_guard = false;
  // Between an executed glBegin and its glEnd (a glBegin compiled with GL_COMPILE does not
  // run): GL's queries are errors there, so the draw guard cannot ask GL about the arrays
  // (protocol_decoders.cpp). It asks at the glBegin instead, once this stream has enabled
  // an array at all.
  bool in_begin = false;
  bool arrays_enabled = false;
  bool begin_arrays_ok = true;
  // Whether the stream's current context is a core profile, whose draws read generic
  // attributes only (GL refuses the fixed-function array queries there with
  // GL_INVALID_ENUM, which the program would then see): -1 until the first draw after
  // crMakeCurrent asks GL.
  int core_profile = -1;
  // Whether it is an OpenGL ES context, which has no GL_*_SWAP_BYTES or GL_*_LSB_FIRST pixel
  // store (pixel_decoders.cpp): -1 until asked after crMakeCurrent.
  int es_context = -1;
  // The client's memory cap (the server's client_memory_mb): a query whose output would be
  // larger is GL_OUT_OF_MEMORY, as GL's own allocation failing would be, and is not made.
  std::uint64_t memory_cap = ~std::uint64_t{0};
};

// Reads the operands of one command: [begin, end) is the command after its 8-byte header.
// The decoder keeps one Reader for a whole payload and points it at each command in turn,
// so that starting a command costs three stores.
class Reader {
 public:
  Reader(const std::byte* base, const std::byte* begin, const std::byte* end, const char* name)
      : base_(base), p_(begin), end_(end), name_(name) {}

  template <class T>
  [[gnu::always_inline]] bool get(T& v) {
    if constexpr (codec::cell_size<T>() == 8) {
      align8();
      if (end_ - p_ < 8) [[unlikely]] {
        short_of("an 8-byte operand");
        return false;
      }
      std::memcpy(&v, p_, 8);
      p_ += 8;
    } else {
      if (end_ - p_ < 4) [[unlikely]] {
        short_of("an operand");
        return false;
      }
      if constexpr (std::is_floating_point_v<T>) {
        std::memcpy(&v, p_, 4);
      } else {
        std::uint32_t u;
        std::memcpy(&u, p_, 4);
        v = static_cast<T>(u);
      }
      p_ += 4;
    }
    return true;
  }
  // An input array of exactly `expected` bytes; points into the message (no copy).
  template <class T>
  bool array(const T*& out, std::uint64_t expected, const char* what) {
    const void* p = nullptr;
    if (!raw_array(&p, expected, what)) return false;
    out = static_cast<const T*>(p);
    return true;
  }
  // A NUL-terminated string operand.
  template <class T>
  bool string(const T*& out, const char* what) {
    const void* p = nullptr;
    if (!raw_string(&p, what)) return false;
    out = static_cast<const T*>(p);
    return true;
  }
  bool fail(const std::string& why);
  // The command decoded but is GL's error `code` (GL_INVALID_OPERATION, ...): it is skipped,
  // the stream goes on, and the program's glGetError sees `code`. Returns true.
  bool gl_error(std::uint32_t code, const std::string& why);
  StreamErrors* stream_errors() const { return errors_; }
  // Keeps an error GL raised for the program's next glGetError (each code once, no log).
  void keep_gl_error(std::uint32_t code);
  const std::string& error() const { return error_; }
  const char* name() const { return name_; }

 private:
  friend class Unpacker;
  // The next command of the same payload.
  void start(const std::byte* begin, const std::byte* end, const char* name) {
    p_ = begin;
    end_ = end;
    name_ = name;
  }
  bool need(std::uint64_t n, const char* what) {
    if (static_cast<std::uint64_t>(end_ - p_) < n) [[unlikely]] {
      short_of(what);
      return false;
    }
    return true;
  }
  // Commands start 8-aligned in the payload and operands are 4-byte cells, so an operand is
  // at most 4 bytes off (and an aligned p_ never passes end_, which is 8-aligned too).
  void align8() { p_ += (p_ - base_) & 4; }
  // Out of line and void, so that the inline paths stay small and the compiler sees that a
  // failed get() returns false without writing its operand.
  [[gnu::cold]] void short_of(const char* what);
  bool raw_array(const void** out, std::uint64_t expected, const char* what);
  bool raw_string(const void** out, const char* what);
  const std::byte* base_;
  const std::byte* p_;
  const std::byte* end_;
  const char* name_;
  std::string error_;
  StreamErrors* errors_ = nullptr;
};

// Tells a query's own GL error from an earlier one: GL's error flag is taken before the call
// (an earlier error stays the program's, for its next glGetError) and after it. GL writes
// nothing into a query's outputs when the query raises an error, so neither does the reply:
// the client's memory keeps what it held. Without per-stream errors (no place to keep the
// flag) it watches nothing.
class ErrorWatch {
 public:
  ErrorWatch(Reader& r, const DispatchTable& t) : r_(r), t_(t) {
    if (r_.stream_errors()) keep(t_.glGetError());
  }
  bool failed() {
    if (!r_.stream_errors()) return false;
    std::uint32_t e = t_.glGetError();
    keep(e);
    return e != 0;
  }

 private:
  void keep(std::uint32_t e) {
    if (e) r_.keep_gl_error(e);
  }
  Reader& r_;
  const DispatchTable& t_;
};

// Where replies to sync commands go (the client's connection, or a test).
class ReplySink {
 public:
  virtual ~ReplySink() = default;
  virtual void send_reply(std::span<const std::byte> payload) = 0;
};

// Storage for an output parameter; too large a size is refused, never allocated: past the
// protocol's limit the stream is malformed (!ok()); past the client's memory cap the query
// is GL_OUT_OF_MEMORY (refused(): not made, its reply carries no output).
template <class T>
class Output {
 public:
  Output(Reader& r, std::uint64_t bytes, const char* what) : bytes_(bytes) {
    if (bytes > codec::kMaxArrayBytes) {
      ok_ = r.fail(std::string("output ") + what + " of " + std::to_string(bytes) +
                   " bytes is over the limit");
      return;
    }
    if (r.stream_errors() && bytes > r.stream_errors()->memory_cap) {
      refused_ = r.gl_error(0x0505 /* GL_OUT_OF_MEMORY */,
                            std::string("output ") + what + " of " + std::to_string(bytes) +
                                " bytes is over the client's memory cap; the query was not made");
      return;
    }
    // Zeroed, whole 8-byte words, and at least 256 bytes: a glGet of a parameter whose count
    // the description underestimates (it says 1 when it does not know) cannot write past it.
    store_.assign(std::max<std::uint64_t>(bytes, 256) / 8 + 2, 0);
  }
  bool ok() const { return ok_; }
  bool refused() const { return refused_; }
  T* data() { return reinterpret_cast<T*>(store_.data()); }
  std::uint64_t bytes() const { return bytes_; }

 private:
  std::uint64_t bytes_;
  std::vector<std::uint64_t> store_;
  bool ok_ = true;
  bool refused_ = false;
};

class ReplyWriter {
 public:
  ReplyWriter(ReplySink& sink, std::uint64_t request_id);
  template <class T>
  void result(T v) {
    std::uint64_t cell = 0;
    std::memcpy(&cell, &v, sizeof(T) <= 8 ? sizeof(T) : 8);
    append(&cell, 8);
  }
  template <class T>
  void output(Output<T>& o) {
    raw_output(o.data(), o.bytes());
  }
  void raw_output(const void* p, std::uint64_t bytes);
  // An output GL did not write (the query raised an error): the client leaves its memory.
  void no_output();
  void send();

 private:
  void append(const void* p, std::size_t n);
  ReplySink& sink_;
  std::vector<std::byte> buf_;
};

using DecodeFn = bool (*)(Reader& r, const DispatchTable& t, ReplySink& reply);

// Generated decoders by slot (nullptr: not generic), and why a command has none.
extern const DecodeFn kGeneratedDecoders[kCommandCount];
extern const char* const kUndecodableReasons[kCommandCount];

// Decodes a whole COMMANDS payload into `table`. Returns false with *error set at the first
// bad command; commands before it have been executed.
class Unpacker {
 public:
  Unpacker();
  // Replaces the decoder of one slot (hand-written decoders register themselves here).
  void set_decoder(std::size_t slot, DecodeFn fn) { by_opcode_[kCommands[slot].opcode].fn = fn; }
  bool decode(std::span<const std::byte> payload, const DispatchTable& table, ReplySink& reply,
              std::string* error);
  std::uint64_t commands_decoded() const { return decoded_; }
  // The GL errors the stream's commands raised here (see StreamErrors); the caller logs and
  // clears `messages`.
  StreamErrors& stream_errors() { return errors_; }

 private:
  // What the loop needs of one opcode, in one place: its decoder (nullptr: none, or an
  // opcode no command has) and its name.
  struct Entry {
    DecodeFn fn = nullptr;
    const char* name = nullptr;
  };
  // A multiple of 8, at least 8 and within what is left (length - 8 wraps for a length
  // under 8, so one comparison checks both bounds).
  static bool length_ok(std::uint32_t length, std::size_t left) {
    return (length & 7) == 0 && std::uint64_t{length} - 8 <= left - 8;
  }
  // Sets *error for the command at `at` (the index-th), which failed a check of decode() or
  // whose decoder failed (then `r` holds why), and returns false.
  [[gnu::cold]] bool refuse(std::span<const std::byte> payload, std::size_t at, std::uint64_t index,
                            const Reader* r, std::string* error);
  std::vector<Entry> by_opcode_;
  std::vector<int> slot_by_opcode_;  // -1 for none
  std::uint64_t decoded_ = 0;
  StreamErrors errors_;
};

}  // namespace tessera::unpacker
