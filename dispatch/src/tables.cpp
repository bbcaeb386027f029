#include "tessera/dispatch/tables.h"

#include <type_traits>

#include "tessera/command_list.h"
#include "tessera/log.h"

namespace tessera {
namespace {

// Thunks depend only on the signature, not on the slot: the slot's instance pointer says
// which command it is. Commands that share a signature share the code (about 900 distinct
// signatures for 3400 commands), which keeps this file quick to compile.
template <class S>
struct Thunk;

template <class R, class... A>
struct Thunk<Slot<R, A...>> {
  static R refuse(void* self, A...) {
    Refuser::refuse(static_cast<Refuser::Entry*>(self));
    if constexpr (!std::is_void_v<R>) return R{};
  }
  static R zero(void*, A...) {
    if constexpr (!std::is_void_v<R>) return R{};
  }
  static R forward(void* self, A... a) {
    auto* e = static_cast<const Forwarder::Entry*>(self);
    return reinterpret_cast<R (*)(A...)>(e->proc)(a...);
  }
  static R forward_guarded(void* self, A... a) {
    auto* e = static_cast<const Forwarder::Entry*>(self);
    struct Scope {
      RealCallGuard* g;
      explicit Scope(RealCallGuard* guard) : g(guard) { g->enter(); }
      ~Scope() { g->leave(); }
    } scope(e->guard);
    return reinterpret_cast<R (*)(A...)>(e->proc)(a...);
  }
};

template <class F>
RawFn as_raw(F fn) {
  return reinterpret_cast<RawFn>(fn);
}

#define TESSERA_REFUSE(i, name) as_raw(&Thunk<decltype(DispatchTable::name)>::refuse),
#define TESSERA_ZERO(i, name) as_raw(&Thunk<decltype(DispatchTable::name)>::zero),
#define TESSERA_FORWARD(i, name) as_raw(&Thunk<decltype(DispatchTable::name)>::forward),
#define TESSERA_FORWARD_GUARDED(i, name) \
  as_raw(&Thunk<decltype(DispatchTable::name)>::forward_guarded),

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
    : reason_(std::move(reason)), entries_(new Entry[kCommandCount]) {
  for (std::size_t i = 0; i < kCommandCount; ++i) {
    entries_[i].owner = this;
    entries_[i].slot = i;
    entries_[i].reported.store(false);
  }
}

void Refuser::refuse(Entry* e) {
  Refuser* r = e->owner;
  if (r->raises_) r->gl_error_.store(0x0502);  // GL_INVALID_OPERATION
  if (e->reported.exchange(true)) return;
  log_error(std::string(kCommands[e->slot].name) + ": " + r->reason_ +
            (r->raises_ ? " (the program's glGetError reports GL_INVALID_OPERATION)" : ""));
}

bool Refuser::refuses(const DispatchTable& table, std::size_t slot) {
  return slot < kCommandCount && raw_slots(table)[slot].fn == refuse_thunks()[slot];
}

void Refuser::fill(DispatchTable& table) {
  RawSlot* s = raw_slots(table);
  const RawFn* refuse = refuse_thunks();
  for (std::size_t i = 0; i < kCommandCount; ++i) s[i] = {refuse[i], &entries_[i]};
}

void Refuser::alias_refused(DispatchTable& table) const {
  RawSlot* s = raw_slots(table);
  for (std::size_t i = 0; i < kCommandCount; ++i) {
    if (s[i].self != &entries_[i] || !kCommands[i].abi_alias) continue;
    int a = find_command(kCommands[i].abi_alias);
    if (a < 0 || s[a].self == &entries_[a]) continue;
    s[i] = s[a];
  }
}

void Forwarder::fill(DispatchTable& table) {
  RawSlot* s = raw_slots(table);
  const RawFn* plain = forward_thunks();
  const RawFn* guarded = guarded_thunks();
  for (std::size_t i = 0; i < kCommandCount; ++i) {
    if (!procs[i]) continue;
    bool glx = kCommands[i].flags & CommandInfo::kGlx;
    entries_[i] = {procs[i], guard};
    s[i] = {glx && guard ? guarded[i] : plain[i], &entries_[i]};
  }
}

void fill_zero(DispatchTable& table) {
  RawSlot* s = raw_slots(table);
  const RawFn* zero = zero_thunks();
  for (std::size_t i = 0; i < kCommandCount; ++i) s[i] = {zero[i], nullptr};
}

}  // namespace tessera
