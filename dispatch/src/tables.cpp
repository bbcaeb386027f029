#include "tessera/dispatch/tables.h"

#include <type_traits>

#include "tessera/command_list.h"
#include "tessera/log.h"

namespace tessera {
namespace {

template <std::size_t I, class S>
struct Thunk;

template <std::size_t I, class R, class... A>
struct Thunk<I, Slot<R, A...>> {
  static R refuse(void* self, A...) {
    static_cast<Refuser*>(self)->refuse(I);
    if constexpr (!std::is_void_v<R>) return R{};
  }
  static R zero(void*, A...) {
    if constexpr (!std::is_void_v<R>) return R{};
  }
  static R forward(void* self, A... a) {
    auto* f = static_cast<const Forwarder*>(self);
    return reinterpret_cast<R (*)(A...)>(f->procs[I])(a...);
  }
  static R forward_guarded(void* self, A... a) {
    auto* f = static_cast<const Forwarder*>(self);
    struct Scope {
      RealCallGuard* g;
      explicit Scope(RealCallGuard* guard) : g(guard) { g->enter(); }
      ~Scope() { g->leave(); }
    } scope(f->guard);
    return reinterpret_cast<R (*)(A...)>(f->procs[I])(a...);
  }
};

template <std::size_t I, class S>
RawFn as_raw(S fn) {
  return reinterpret_cast<RawFn>(fn);
}

#define TESSERA_REFUSE(i, name) \
  as_raw<i>(&Thunk<i, decltype(DispatchTable::name)>::refuse),
#define TESSERA_ZERO(i, name) as_raw<i>(&Thunk<i, decltype(DispatchTable::name)>::zero),
#define TESSERA_FORWARD(i, name) \
  as_raw<i>(&Thunk<i, decltype(DispatchTable::name)>::forward),
#define TESSERA_FORWARD_GUARDED(i, name) \
  as_raw<i>(&Thunk<i, decltype(DispatchTable::name)>::forward_guarded),

// Built on first use, not at static-initialisation time: the casts make them dynamic
// initialisers, and the faker fills its no-context table from a load-time constructor that
// may run before this file's initialisers.
const RawFn* refuse_thunks() {
  static const RawFn t[kCommandCount] = {TESSERA_COMMANDS(TESSERA_REFUSE)};
  return t;
}
const RawFn* zero_thunks() {
  static const RawFn t[kCommandCount] = {TESSERA_COMMANDS(TESSERA_ZERO)};
  return t;
}
const RawFn* forward_thunks() {
  static const RawFn t[kCommandCount] = {TESSERA_COMMANDS(TESSERA_FORWARD)};
  return t;
}
const RawFn* guarded_thunks() {
  static const RawFn t[kCommandCount] = {TESSERA_COMMANDS(TESSERA_FORWARD_GUARDED)};
  return t;
}

}  // namespace

Refuser::Refuser(std::string reason)
    : reason_(std::move(reason)), reported_(new std::atomic<bool>[kCommandCount]) {
  for (std::size_t i = 0; i < kCommandCount; ++i) reported_[i].store(false);
}

void Refuser::refuse(std::size_t slot) {
  if (reported_[slot].exchange(true)) return;
  log_error(std::string(kCommands[slot].name) + ": " + reason_);
}

void Refuser::fill(DispatchTable& table) {
  RawSlot* s = raw_slots(table);
  const RawFn* refuse = refuse_thunks();
  for (std::size_t i = 0; i < kCommandCount; ++i) s[i] = {refuse[i], this};
}

void Forwarder::fill(DispatchTable& table) {
  RawSlot* s = raw_slots(table);
  const RawFn* plain = forward_thunks();
  const RawFn* guarded = guarded_thunks();
  for (std::size_t i = 0; i < kCommandCount; ++i) {
    if (!procs[i]) continue;
    bool glx = kCommands[i].flags & CommandInfo::kGlx;
    s[i] = {glx && guard ? guarded[i] : plain[i], this};
  }
}

void fill_zero(DispatchTable& table) {
  RawSlot* s = raw_slots(table);
  const RawFn* zero = zero_thunks();
  for (std::size_t i = 0; i < kCommandCount; ++i) s[i] = {zero[i], nullptr};
}

}  // namespace tessera
