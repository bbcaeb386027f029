#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "tessera/dispatch/command_info.h"

namespace tessera {

// Fills every slot with a function that reports "<command>: <reason>" once per command and
// returns a zero value. Used where a call has nowhere to go: no current context, the end of
// an SPU chain, a command the system libGL lacks.
class Refuser {
 public:
  explicit Refuser(std::string reason);
  void fill(DispatchTable& table);
  // Every slot still refused whose command has an ABI alias (CommandInfo::abi_alias) that is
  // not refused takes the alias's slot. Called once the table's other slots are installed.
  void alias_refused(DispatchTable& table) const;
  const std::string& reason() const { return reason_; }
  // A refused call is then the program's GL error: GL_INVALID_OPERATION, which the caller's
  // glGetError reports before anything else (take_gl_error). Off for tables where no program
  // asks (no current context, the end of a chain).
  void raise_gl_errors() { raises_ = true; }
  // Whether `table`'s slot holds a refusal (of any Refuser): for tables of what travels.
  static bool refuses(const DispatchTable& table, std::size_t slot);
  // The error a refused call raised since the last take, or 0.
  std::uint32_t take_gl_error() { return gl_error_.exchange(0); }
  // A GL error the application side found itself (a call it answers without a server): as
  // GL's error flag, the first one stays until glGetError takes it.
  void raise(std::uint32_t error) {
    std::uint32_t none = 0;
    gl_error_.compare_exchange_strong(none, error);
  }

  // A slot's instance pointer is its Entry, so one thunk per signature serves every slot.
  struct Entry {
    Refuser* owner;
    std::size_t slot;
    std::atomic<bool> reported;
  };
  static void refuse(Entry* e);

 private:
  std::string reason_;
  std::unique_ptr<Entry[]> entries_;
  bool raises_ = false;
  std::atomic<std::uint32_t> gl_error_{0};
};

// Wraps calls into a real library (GLX ones only) so the faker knows its own exports are
// being re-entered from inside that library.
class RealCallGuard {
 public:
  virtual ~RealCallGuard() = default;
  virtual void enter() = 0;
  virtual void leave() = 0;
};

// Forwards each slot to a real C function (procs[slot]); slots whose proc is null keep what
// the table already held. GLX slots go through `guard`, if one is given.
struct Forwarder {
  std::array<void*, kCommandCount> procs{};
  RealCallGuard* guard = nullptr;
  void fill(DispatchTable& table);

  // A slot's instance pointer is its Entry, so one thunk per signature serves every slot.
  struct Entry {
    void* proc;
    RealCallGuard* guard;
  };

 private:
  std::array<Entry, kCommandCount> entries_{};
};

// Fills every slot with a function that does nothing and returns a zero value.
void fill_zero(DispatchTable& table);

}  // namespace tessera
