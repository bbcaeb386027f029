#include "thread_turns.h"

#include <linux/membarrier.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <thread>
#include <type_traits>

#include "tessera/command_list.h"

namespace tessera::tilesort {

std::uintptr_t thread_token() {
#if defined(__x86_64__) && defined(__linux__)
  // glibc keeps the thread's own descriptor address at %fs:0: pthread_self() without a call.
  std::uintptr_t v;
  asm("mov %%fs:0, %0" : "=r"(v));
  return v;
#else
  return reinterpret_cast<std::uintptr_t>(pthread_self());
#endif
}

namespace {

bool register_membarrier() {
  long cmds = syscall(SYS_membarrier, MEMBARRIER_CMD_QUERY, 0, 0);
  if (cmds < 0 || !(cmds & MEMBARRIER_CMD_PRIVATE_EXPEDITED)) return false;
  return syscall(SYS_membarrier, MEMBARRIER_CMD_REGISTER_PRIVATE_EXPEDITED, 0, 0) == 0;
}

void fence_every_thread() {
  (void)syscall(SYS_membarrier, MEMBARRIER_CMD_PRIVATE_EXPEDITED, 0, 0);
}

template <class S>
struct Thunk;

template <class R, class... A>
struct Thunk<Slot<R, A...>> {
  static R call(void* self, A... a) {
    auto* e = static_cast<ThreadTurns::Entry*>(self);
    ThreadTurns& t = *e->turns;
    Slot<R, A...> inner{reinterpret_cast<typename Slot<R, A...>::Fn>(e->inner.fn), e->inner.self};
    const std::uintptr_t me = thread_token();
    if (!e->always && t.alone(me)) [[likely]] {
      t.enter_alone();
      if (t.alone(me)) [[likely]] {
        struct Leave {
          ThreadTurns& t;
          ~Leave() { t.leave_alone(); }
        } leave{t};
        return inner(a...);
      }
      t.leave_alone();
    }
    t.take(me);
    struct GiveBack {
      ThreadTurns& t;
      std::uintptr_t me;
      ~GiveBack() { t.give_back(me); }
    } give_back{t, me};
    return inner(a...);
  }
};

}  // namespace

ThreadTurns::ThreadTurns() {
  if (!register_membarrier()) turns_.store(true);
}

void ThreadTurns::wrap(DispatchTable& table, Target* target) {
  target_ = target;
#define TESSERA_WRAP_TURN(i, name)                            \
  {                                                           \
    Entry& e = entries_[i];                                   \
    e.turns = this;                                           \
    e.inner = raw_slots(table)[i];                            \
    e.always = (kCommands[i].flags & CommandInfo::kGlx) != 0; \
    table.name.fn = &Thunk<decltype(table.name)>::call;       \
    table.name.self = &e;                                     \
  }
  TESSERA_COMMANDS(TESSERA_WRAP_TURN)
#undef TESSERA_WRAP_TURN
}

void ThreadTurns::take(std::uintptr_t me) {
  std::unique_lock lock(mu_);
  if (!turns_.load(std::memory_order_relaxed)) {
    if (owner_.load(std::memory_order_relaxed) == 0) {
      owner_.store(me, std::memory_order_relaxed);
      last_ = me;
    } else if (owner_.load(std::memory_order_relaxed) != me) {
      // A second thread: from now on every call takes its turn. The first thread may be in a
      // call that began before it could see that; wait for it to end.
      turns_.store(true, std::memory_order_relaxed);
      fence_every_thread();
      while (in_call_.load(std::memory_order_acquire) > 0) {
        lock.unlock();
        std::this_thread::yield();
        lock.lock();
      }
      // Between its glBegin and glEnd (or inside a list), the first thread keeps the turn.
      if (holder_ == 0 && target_->keeps_turn()) holder_ = last_;
    }
  }
  cv_.wait(lock, [&] { return holder_ == 0 || holder_ == me; });
  holder_ = me;
  ++depth_;
  if (last_ != me) {
    const std::uintptr_t from = last_;
    last_ = me;
    lock.unlock();  // the turn is this thread's: the switch needs no lock
    target_->switch_threads(from, me);
  }
}

void ThreadTurns::give_back(std::uintptr_t me) {
  std::lock_guard lock(mu_);
  if (holder_ != me) return;
  if (--depth_ > 0 || target_->keeps_turn()) return;
  holder_ = 0;
  cv_.notify_all();
}

}  // namespace tessera::tilesort
