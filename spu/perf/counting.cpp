// The slot function of every command perf has no special code for: count the call, note a
// vertex if the command provokes one, time it if it blocks, and pass it on. One template over
// the slot's signature; the Entry tells which command it is, so commands that share a
// signature share the code (as in dispatch/src/tables.cpp).

#include <type_traits>

#include "perf_spu.h"
#include "tessera/command_list.h"

namespace tessera::perf {
namespace {

// glVertexAttrib*(index, ...) provokes a vertex only for attribute 0.
inline bool index_zero() {
  return false;
}
template <class T, class... Rest>
bool index_zero(T first, Rest...) {
  if constexpr (std::is_same_v<T, GLuint>) {
    return first == 0;
  } else {
    return false;
  }
}

template <class S>
struct Thunk;

template <class R, class... A>
struct Thunk<Slot<R, A...>> {
  static R count(void* self, A... a) {
    auto* e = static_cast<const PerfSpu::Entry*>(self);
    PerfSpu& p = *e->owner;
    p.call(e->slot);
    if (e->role == VertexRole::kVertex || (e->role == VertexRole::kAttrib && index_zero(a...)))
      p.provoke();
    auto fn = reinterpret_cast<R (*)(void*, A...)>(e->next.fn);
    if (e->timer == kNoTimer) return fn(e->next.self, a...);
    Stopwatch w(p.timer(static_cast<Timer>(e->timer)));
    return fn(e->next.self, a...);
  }
};

template <class F>
RawFn as_raw(F fn) {
  return reinterpret_cast<RawFn>(fn);
}

#define TESSERA_PERF_COUNT(i, name) as_raw(&Thunk<decltype(DispatchTable::name)>::count),

const RawFn* count_thunks() {
  static const RawFn t[kCommandCount] = {TESSERA_COMMANDS(TESSERA_PERF_COUNT)};
  return t;
}

std::uint8_t timer_of(std::size_t slot) {
  std::string_view n = kCommands[slot].name;
  if (n == "glBarrierExecCR") return kTimeBarrier;
  if (n == "glSemaphorePCR") return kTimeSemaphore;
  // GLX answers locally behind pack (and is not a round trip anywhere else either).
  std::uint32_t f = kCommands[slot].flags;
  if ((f & CommandInfo::kSync) && !(f & CommandInfo::kGlx)) return kTimeSync;
  return kNoTimer;
}

}  // namespace

void PerfSpu::install_counting() {
  entries_.reset(new Entry[kCommandCount]);
  categories_.resize(kCommandCount);
  const RawSlot* next = raw_slots(next_);
  RawSlot* mine = raw_slots(table);
  const RawFn* thunks = count_thunks();
  for (std::size_t i = 0; i < kCommandCount; ++i) {
    const CommandInfo& c = kCommands[i];
    categories_[i] = category_of(c.name, c.flags, c.category);
    entries_[i] = {this, next[i], static_cast<std::uint32_t>(i), timer_of(i), vertex_role(c.name)};
    mine[i] = {thunks[i], &entries_[i]};
  }
}

}  // namespace tessera::perf
