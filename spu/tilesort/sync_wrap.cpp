#include "sync_wrap.h"

#include "tessera/command_list.h"

namespace tessera::tilesort {
namespace {

template <class S>
struct Thunk;

template <class R, class... A>
struct Thunk<Slot<R, A...>> {
  static R call(void* self, A... a) {
    auto* e = static_cast<SyncWrapper::Entry*>(self);
    Slot<R, A...> inner{reinterpret_cast<typename Slot<R, A...>::Fn>(e->inner.fn), e->inner.self};
    e->routing->before_sync(e->slot);
    if constexpr (std::is_void_v<R>) {
      inner(a...);
      e->routing->after_sync(e->slot);
    } else {
      R r = inner(a...);
      e->routing->after_sync(e->slot);
      return r;
    }
  }
};

}  // namespace

void SyncWrapper::wrap(DispatchTable& table, SyncRouting* routing) {
  constexpr std::uint32_t kSkip = CommandInfo::kGlx | CommandInfo::kWindowSystem;
  // Tessera's own sync commands travel like GL's (the window-system ones are the SPU's).
  auto wrapped = [&](std::size_t i) {
    if (!(kCommands[i].flags & CommandInfo::kSync)) return false;
    return !(kCommands[i].flags & kSkip) || i == slot::crGetRenderModeData ||
           i == slot::crGetUniformData;
  };
#define TESSERA_WRAP_SYNC(i, name)                      \
  if (wrapped(i)) {                                     \
    Entry& e = entries_[i];                             \
    e.routing = routing;                                \
    e.slot = i;                                         \
    e.inner = raw_slots(table)[i];                      \
    table.name.fn = &Thunk<decltype(table.name)>::call; \
    table.name.self = &e;                               \
  }
  TESSERA_COMMANDS(TESSERA_WRAP_SYNC)
#undef TESSERA_WRAP_SYNC
}

}  // namespace tessera::tilesort
