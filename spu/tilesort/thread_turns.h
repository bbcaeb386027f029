#pragma once

// Tilesort is one encoder (one packer, one router, one set of retained objects), so the
// threads of a program that draw through it take turns: each call is one thread's turn, and
// a thread that takes over from another first has the SPU switch to its binding (its
// context and drawables on the wire). A thread keeps its turn across calls while the SPU says
// it must (between glBegin and glEnd, while a display list is compiled).
//
// A program that draws from one thread pays almost nothing: that thread's calls take no lock
// until a second thread calls. The switch to turns must not cut into a call the first thread
// is making without the lock; it marks its calls with plain stores, and the second thread
// reads them after membarrier(2), which puts a full fence on every thread of the process (the
// asymmetric fence of liburcu and folly), so the first thread's hot path needs none. Where
// membarrier is not available, every call takes its turn from the start.

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "tessera/dispatch/command_info.h"

namespace tessera::tilesort {

// What identifies a thread here: cheap to read on every call (one load on x86-64 Linux).
std::uintptr_t thread_token();

class ThreadTurns {
 public:
  class Target {
   public:
    virtual ~Target() = default;
    // Thread `from` had the last turn; thread `to` takes the next. Called with the turn held.
    virtual void switch_threads(std::uintptr_t from, std::uintptr_t to) = 0;
    // Whether the thread that has the turn must keep it after its call returns.
    virtual bool keeps_turn() const = 0;
  };

  ThreadTurns();
  // Wraps every slot of `table` (its current contents are called inside the wrapper). GLX
  // slots take their turn always: they are rare, and they change what a switch restores.
  void wrap(DispatchTable& table, Target* target);
  // Whether threads take turns now (a second thread has called, or membarrier is missing).
  bool taking_turns() const { return turns_.load(std::memory_order_relaxed); }

  struct Entry {
    ThreadTurns* turns;
    RawSlot inner;
    bool always;  // a GLX slot
  };

  // The lock-free path: only for the one thread that has called so far, until another does.
  bool alone(std::uintptr_t me) const {
    return !turns_.load(std::memory_order_relaxed) && owner_.load(std::memory_order_relaxed) == me;
  }
  void enter_alone() {
    in_call_.store(in_call_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    std::atomic_signal_fence(std::memory_order_seq_cst);
  }
  void leave_alone() {
    in_call_.store(in_call_.load(std::memory_order_relaxed) - 1, std::memory_order_release);
  }
  void take(std::uintptr_t me);
  void give_back(std::uintptr_t me);

 private:
  Target* target_ = nullptr;
  std::atomic<bool> turns_{false};
  std::atomic<std::uintptr_t> owner_{0};  // the thread that calls alone, 0 before any call
  std::atomic<int> in_call_{0};           // its calls in progress (written by it only)
  std::mutex mu_;
  std::condition_variable cv_;
  std::uintptr_t holder_ = 0;  // the thread whose turn it is (0: nobody's)
  int depth_ = 0;              // the holder's calls in progress (they nest)
  std::uintptr_t last_ = 0;    // the thread whose binding the SPU has now
  std::array<Entry, kCommandCount> entries_{};
};

}  // namespace tessera::tilesort
