#pragma once

namespace tessera {

// A dispatch slot: the function that handles one command and the SPU instance it belongs
// to. Every SPU function takes its instance first, so SPUs keep their state in objects and
// the same SPU can appear twice in one chain.
template <class R, class... A>
struct Slot {
  using Fn = R (*)(void* self, A...);
  using Real = R (*)(A...);  // the command's own C signature
  Fn fn;
  void* self;
  R operator()(A... a) const { return fn(self, a...); }
};

// The type-erased view of a slot, for code that fills a whole table by index.
using RawFn = void (*)();
struct RawSlot {
  RawFn fn;
  void* self;
};

}  // namespace tessera
