#pragma once

// The server's run queue. Every client's stream is decoded by a thread of its own, but only
// the stream holding the turn calls the server's one SPU chain, so all clients draw into the
// same windows, in an order the scheduler decides:
// - the turn passes between streams at message boundaries, first come first served, and
//   never while a stream is inside glBegin/glEnd or compiling a list (ClientSession keeps it);
// - a stream that reaches a barrier, a semaphore it cannot pass, or the swap of a window
//   other clients have not swapped yet is parked: it gives up the turn and the others go on.
//   The program behind it is not blocked; its messages queue up in the server.
// - parked streams that are released queue for the turn in the order they were released, so
//   semaphore waiters run in the order they waited.
// A watchdog reports streams parked longer than the deadlock timeout, naming every client and
// what it waits on.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tessera/dispatch_table.h"
#include "tessera/net/connection.h"
#include "tessera/spu/spu.h"

namespace tessera::server {

// One client's stream as the scheduler sees it. ClientSession owns it; the scheduler's lock
// guards the fields after `connection`.
class Stream {
 public:
  Stream(std::string name, const net::Connection* connection)
      : name_(std::move(name)), connection_(connection) {}
  const std::string& name() const { return name_; }

 private:
  friend class Scheduler;
  enum class Wait { kNone, kBarrier, kSemaphore, kSwap };
  std::string name_;
  const net::Connection* connection_;
  Wait wait_ = Wait::kNone;
  GLuint wait_name_ = 0;         // the barrier, semaphore or window waited on
  std::uint64_t wait_swap_ = 0;  // kSwap: the window's swap that releases it
  bool granted_ = false;         // what it waited on happened; it queues for the turn
  bool cancelled_ = false;       // given up by the watchdog: its client is gone
  bool gone_ = false;            // its client has gone away (the stream may still run)
  bool reported_ = false;        // this wait is in a deadlock report already
  bool has_current_ = false;     // has a context bound on its thread
  std::chrono::steady_clock::time_point parked_at_{};
  net::ConnectionStats at_join_{};   // the handshake's share, nobody's frame
  std::uint64_t parked_ns_[3] = {};  // barrier, semaphore, swap
  // Woken for this stream only: with many clients, waking every waiter at every hand-over
  // of the turn costs more than the drawing between two barriers.
  std::condition_variable cv_;
};

struct SchedulerOptions {
  // A stream parked this long is reported (with every other client's state). 0: never.
  std::chrono::milliseconds deadlock_timeout{30000};
};

class Scheduler {
 public:
  // `head` is the shared chain's head, where windows are created and swaps go; `terminal` is
  // its last SPU (render), whose glFinish completes a stream's drawing before another
  // stream draws into the same window, without perf counting those finishes.
  Scheduler(const DispatchTable& head, const DispatchTable& terminal, SchedulerOptions options);
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  void join(Stream& s);
  // With the turn held; the stream's windows must have been detached.
  void leave(Stream& s);
  void client_gone(Stream& s);

  // Waits for the turn. False when the server is stopping (then the caller must not call
  // the chain, but may still take_final_turn for its clean-up).
  bool take_turn(Stream& s);
  // The turn for a stream's last calls, also while stopping.
  void take_final_turn(Stream& s);
  void give_turn(Stream& s);
  void stop();

  // GL_CR_synchronization, with the turn held. The Exec and P calls may park the stream;
  // they return false when it was cancelled or the server stops while it waited.
  void barrier_create(Stream& s, GLuint name, GLuint count);
  void barrier_destroy(Stream& s, GLuint name);
  bool barrier_exec(Stream& s, GLuint name);
  void semaphore_create(Stream& s, GLuint name, GLuint value);
  void semaphore_destroy(Stream& s, GLuint name);
  bool semaphore_p(Stream& s, GLuint name);
  void semaphore_v(Stream& s, GLuint name);

  // Windows are shared by key ("tile 3", or "window 1" for one that shows no tile): the first
  // client creates the window, later ones attach to it. Returns the server's id for it.
  GLuint attach_window(Stream& s, const std::string& key, GLuint id_if_new, GLuint visual,
                       GLsizei width, GLsizei height, GLint tile, const GLint tile_rect[4]);
  void detach_window(Stream& s, GLuint id);
  // A window's swaps are combined: its k-th swap happens when every client attached to it has
  // asked for its k-th; those that asked earlier are parked until then.
  bool swap(Stream& s, GLuint id, GLuint flags);
  void set_current(Stream& s, bool has_current);

  GLuint new_context_id();
  // Every stream and what it does or waits on, one per line (the deadlock report's lines).
  std::string report() const;
  // What every client connection carried (those gone included), as one: perf's view of a
  // server whose chain serves them all.
  ConnectionCounters connection_totals() const;

 private:
  struct Barrier {
    GLuint count = 0;  // 0: every connected client
    std::vector<Stream*> waiting;
    // Arrivals of streams given up while they waited (their clients had gone): still counted,
    // so the live ones are released when they would have been.
    std::size_t ghosts = 0;
  };
  struct Semaphore {
    std::int64_t value = 0;
    std::deque<Stream*> waiting;
  };
  struct Window {
    GLuint id = 0;
    std::string key;
    std::map<Stream*, std::uint64_t> swaps;  // attached clients and how often each swapped
    std::uint64_t done = 0;                  // swaps carried out
    std::vector<Stream*> parked;             // waiting for the next swap
  };

  // With mu_ held (lock) and the turn: gives up the turn until the stream is granted.
  bool park(std::unique_lock<std::mutex>& lock, Stream& s, Stream::Wait what, GLuint name);
  void grant(Stream& s);
  // mu_ held: grants every waiter, in order, and empties the list.
  template <class Waiters>
  void release(Waiters& waiting);
  // glBarrierDestroyCR, glSemaphoreDestroyCR: waiters go on, with a warning.
  template <class Objects>
  void destroy(Objects& objects, Stream& s, GLuint name, const char* call);
  bool swap_complete(const Window& w) const;
  // Swaps the windows whose every client has swapped (after a client left); mu_ held; the
  // swaps to forward are appended.
  void complete_swaps(std::vector<GLuint>* to_swap);
  void release_count_zero_barriers();
  static void add_stats(const Stream& s, ConnectionCounters* to);
  void finish_drawing(Stream& s);
  void finish_drawing_locked(Stream& s);  // mu_ held
  // mu_ held: the turn is free; the first stream in line may take it.
  void wake_next();
  std::string describe(const Stream& s) const;
  void watchdog();
  // mu_ held: gives up a parked stream whose client has gone (watchdog).
  void give_up(Stream& s);

  const DispatchTable& head_;
  const DispatchTable& terminal_;
  SchedulerOptions options_;

  mutable std::mutex mu_;
  std::condition_variable final_cv_;     // take_final_turn's waiters
  std::condition_variable watchdog_cv_;  // wakes the watchdog to stop
  std::vector<Stream*> streams_;
  Stream* running_ = nullptr;
  std::deque<Stream*> ready_;
  bool stopping_ = false;
  std::map<GLuint, Barrier> barriers_;
  std::map<GLuint, Semaphore> semaphores_;
  std::map<GLuint, Window> windows_;  // by server id
  std::map<std::string, GLuint> window_keys_;
  GLuint next_context_ = 1;
  ConnectionCounters departed_;  // counters of connections gone
  std::thread watchdog_;
};

}  // namespace tessera::server
