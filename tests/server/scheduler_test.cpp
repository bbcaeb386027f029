// The scheduler's rules with threads standing in for client streams: what each stream does
// while it holds the turn goes into one log, so the log is the order the server ran them in.

// gtest first: the X11 headers the SPU interface brings in define None, which gtest uses.
#include <gtest/gtest.h>
// (keeps the order)
#include "scheduler.h"

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "session_table.h"
#include "tessera/dispatch/tables.h"

namespace tessera::server {
namespace {

using namespace std::chrono_literals;

// A chain that only counts swaps and windows made.
struct FakeChain {
  DispatchTable table{};
  int swaps = 0, windows = 0, tiles = 0;
  FakeChain() {
    fill_zero(table);
    table.crSwapBuffers = {[](void* s, GLuint, GLuint) { ++static_cast<FakeChain*>(s)->swaps; },
                           this};
    table.crWindowCreate = {
        [](void* s, GLuint, GLuint, GLsizei, GLsizei) { ++static_cast<FakeChain*>(s)->windows; },
        this};
    table.crWindowTile = {[](void* s, GLuint, GLint, GLint, GLint, GLsizei, GLsizei) {
                            ++static_cast<FakeChain*>(s)->tiles;
                          },
                          this};
  }
};

class SchedulerTest : public ::testing::Test {
 protected:
  FakeChain chain;
  Scheduler scheduler{chain.table, chain.table, SchedulerOptions{0ms}};
  std::mutex log_mu;
  std::vector<std::string> log;

  void note(const std::string& what) {
    std::lock_guard lock(log_mu);
    log.push_back(what);
  }
  // Runs `body` as stream `name`'s turn, on a thread of its own.
  std::thread client(Stream& s, std::function<void()> body) {
    return std::thread([this, &s, body] {
      ASSERT_TRUE(scheduler.take_turn(s));
      body();
      scheduler.give_turn(s);
    });
  }
  // Waits until the report says `text` (a stream is parked where the test wants it).
  void wait_for(const std::string& text) {
    for (int i = 0; i < 5000 && scheduler.report().find(text) == std::string::npos; ++i)
      std::this_thread::sleep_for(1ms);
    ASSERT_NE(scheduler.report().find(text), std::string::npos) << scheduler.report();
  }
  int position(const std::string& entry) {
    for (std::size_t i = 0; i < log.size(); ++i)
      if (log[i] == entry) return int(i);
    ADD_FAILURE() << entry << " is not in the log";
    return -1;
  }
};

TEST_F(SchedulerTest, ABarrierHoldsEveryStreamUntilCountHaveArrived) {
  Stream a("a", nullptr), b("b", nullptr), c("c", nullptr);
  for (Stream* s : {&a, &b, &c}) scheduler.join(*s);
  std::vector<std::thread> t;
  for (Stream* s : {&a, &b}) {
    t.push_back(client(*s, [this, s] {
      scheduler.barrier_create(*s, 1, 3);
      note("before " + s->name());
      EXPECT_TRUE(scheduler.barrier_exec(*s, 1));
      note("after " + s->name());
    }));
    wait_for(s->name() + ": waits at barrier 1");  // a arrives first, then b
  }
  wait_for("a: waits at barrier 1 (2 of 3 arrived)");
  {
    std::lock_guard lock(log_mu);
    EXPECT_EQ(log.size(), 2u);  // neither has passed
  }
  t.push_back(client(c, [this, &c] {
    scheduler.barrier_create(c, 1, 3);
    note("before c");
    EXPECT_TRUE(scheduler.barrier_exec(c, 1));
    note("after c");
  }));
  for (auto& th : t) th.join();
  ASSERT_EQ(log.size(), 6u);
  for (const char* n : {"a", "b", "c"})
    EXPECT_LT(position("before c"), position(std::string("after ") + n));
  // Released streams run in the order they were released: a and b, as they arrived.
  EXPECT_LT(position("after a"), position("after b"));
  for (Stream* s : {&a, &b, &c}) scheduler.leave(*s);
}

TEST_F(SchedulerTest, ABarrierIsReadyForItsNextUseOnceReleased) {
  Stream a("a", nullptr), b("b", nullptr);
  scheduler.join(a);
  scheduler.join(b);
  auto rounds = [this](Stream& s) {
    return [this, &s] {
      scheduler.barrier_create(s, 4, 0);  // 0: every stream there is
      for (int k = 0; k < 3; ++k) {
        note(s.name() + " " + std::to_string(k));
        EXPECT_TRUE(scheduler.barrier_exec(s, 4));
      }
    };
  };
  std::thread ta = client(a, rounds(a)), tb = client(b, rounds(b));
  ta.join();
  tb.join();
  ASSERT_EQ(log.size(), 6u);
  for (int k = 1; k < 3; ++k)
    for (const char* x : {"a", "b"})
      for (const char* y : {"a", "b"})
        EXPECT_LT(position(std::string(x) + " " + std::to_string(k - 1)),
                  position(std::string(y) + " " + std::to_string(k)));
  scheduler.leave(a);
  scheduler.leave(b);
}

TEST_F(SchedulerTest, ASemaphoreWakesItsWaitersInTheOrderTheyWaited) {
  Stream a("a", nullptr), b("b", nullptr), v("v", nullptr);
  for (Stream* s : {&a, &b, &v}) scheduler.join(*s);
  auto waiter = [this](Stream& s) {
    return [this, &s] {
      scheduler.semaphore_create(s, 7, 0);
      EXPECT_TRUE(scheduler.semaphore_p(s, 7));
      note("got " + s.name());
    };
  };
  std::thread tb = client(b, waiter(b));
  wait_for("b: waits on semaphore 7");
  std::thread ta = client(a, waiter(a));
  wait_for("a: waits on semaphore 7 (value 0, 2 waiting)");
  std::thread tv = client(v, [this, &v] {
    note("v");
    scheduler.semaphore_v(v, 7);
    scheduler.semaphore_v(v, 7);
    scheduler.semaphore_v(v, 7);  // nobody left waiting: the value goes to 1
  });
  tv.join();
  ta.join();
  tb.join();
  EXPECT_EQ(log, (std::vector<std::string>{"v", "got b", "got a"}));
  // The value left over lets the next P pass at once.
  std::thread again = client(a, [this, &a] { EXPECT_TRUE(scheduler.semaphore_p(a, 7)); });
  again.join();
  for (Stream* s : {&a, &b, &v}) scheduler.leave(*s);
}

TEST_F(SchedulerTest, AWindowSwapsOnceEveryAttachedStreamHasSwapped) {
  Stream a("a", nullptr), b("b", nullptr);
  scheduler.join(a);
  scheduler.join(b);
  GLint rect[4] = {0, 0, 64, 64};
  GLuint wa = scheduler.attach_window(a, "tile 0", 1, 0, 64, 64, 0, rect);
  GLuint wb = scheduler.attach_window(b, "tile 0", 1, 0, 64, 64, 0, rect);
  EXPECT_EQ(wa, wb);
  EXPECT_EQ(chain.windows, 1);
  EXPECT_EQ(chain.tiles, 1);
  std::thread ta = client(a, [this, &a, wa] {
    EXPECT_TRUE(scheduler.swap(a, wa, 0));
    note("a swapped");
  });
  wait_for("a: waits for swap 1 of window 1 (not swapped yet: b)");
  EXPECT_EQ(chain.swaps, 0);
  std::thread tb = client(b, [this, &b, wb] {
    EXPECT_TRUE(scheduler.swap(b, wb, 0));
    note("b swapped");
  });
  ta.join();
  tb.join();
  EXPECT_EQ(chain.swaps, 1);
  EXPECT_EQ(log, (std::vector<std::string>{"b swapped", "a swapped"}));
  // A stream that leaves no longer holds the window's swaps up.
  scheduler.take_final_turn(b);
  scheduler.detach_window(b, wb);
  scheduler.leave(b);
  scheduler.give_turn(b);
  std::thread alone = client(a, [this, &a, wa] { EXPECT_TRUE(scheduler.swap(a, wa, 0)); });
  alone.join();
  EXPECT_EQ(chain.swaps, 2);
  scheduler.detach_window(a, wa);
  scheduler.leave(a);
}

TEST_F(SchedulerTest, StreamsOfGoneClientsParkedForeverAreDroppedByTheWatchdog) {
  Scheduler watched(chain.table, chain.table, SchedulerOptions{20ms});
  Stream a("a", nullptr), b("b", nullptr);
  watched.join(a);
  watched.join(b);
  auto stuck = [&](Stream& s) {
    return std::thread([&] {
      ASSERT_TRUE(watched.take_turn(s));
      watched.barrier_create(s, 3, 3);
      watched.client_gone(s);
      EXPECT_FALSE(watched.barrier_exec(s, 3));  // given up, not released
      watched.take_final_turn(s);
      watched.leave(s);
      watched.give_turn(s);
    });
  };
  std::thread ta = stuck(a), tb = stuck(b);
  ta.join();
  tb.join();
  EXPECT_EQ(watched.report(), "");
}

// A client drawing throughout must not find the server holding every vanished client: one
// gone and parked longer than the deadlock timeout is given up although another stream is
// live, and its arrival still counts for the barrier's live waiters.
TEST_F(SchedulerTest, AGoneStreamParkedTooLongIsGivenUpWhileOthersLiveAndItsArrivalCounts) {
  Scheduler watched(chain.table, chain.table, SchedulerOptions{20ms});
  Stream ghost("ghost", nullptr), live("live", nullptr), late("late", nullptr);
  for (Stream* s : {&ghost, &live, &late}) watched.join(*s);
  std::thread tg([&] {
    ASSERT_TRUE(watched.take_turn(ghost));
    watched.barrier_create(ghost, 9, 2);
    watched.client_gone(ghost);
    EXPECT_FALSE(watched.barrier_exec(ghost, 9));  // given up, not released
    watched.take_final_turn(ghost);
    watched.leave(ghost);
    watched.give_turn(ghost);
  });
  tg.join();  // returns only once the watchdog gave it up: `live` never parked
  // The barrier of two had the ghost's arrival: the next stream to reach it passes at once.
  ASSERT_TRUE(watched.take_turn(late));
  EXPECT_TRUE(watched.barrier_exec(late, 9));
  watched.give_turn(late);
  for (Stream* s : {&live, &late}) watched.leave(*s);
  EXPECT_EQ(watched.report(), "");
}

TEST_F(SchedulerTest, SessionsKeepTheTurnInsideBeginEndAndListsAndRefuseToParkThere) {
  Stream a("a", nullptr), b("b", nullptr);
  scheduler.join(a);
  scheduler.join(b);
  SessionTable t(scheduler, a, chain.table);
  ASSERT_TRUE(scheduler.take_turn(a));
  t.table().glBarrierCreateCR(5, 2);
  t.table().glBegin(0x0004);
  EXPECT_TRUE(t.keeps_turn());
  t.table().glBarrierExecCR(5);  // refused: it would switch streams inside glBegin
  t.table().glEnd();
  EXPECT_FALSE(t.keeps_turn());
  t.table().glNewList(1, 0x1300);
  EXPECT_TRUE(t.keeps_turn());
  t.table().glSemaphorePCR(9);  // refused too (and there is no semaphore 9)
  t.table().glEndList();
  EXPECT_FALSE(t.keeps_turn());
  EXPECT_EQ(scheduler.report().find("waits"), std::string::npos) << scheduler.report();
  EXPECT_FALSE(t.cancelled());
  t.end();
  scheduler.leave(a);
  scheduler.give_turn(a);
  scheduler.leave(b);
}

TEST_F(SchedulerTest, ClientsShareWindowsByTileAndByTheirOwnIds) {
  Stream a("a", nullptr), b("b", nullptr);
  scheduler.join(a);
  scheduler.join(b);
  SessionTable ta(scheduler, a, chain.table), tb(scheduler, b, chain.table);
  // Tilesort's pair: create, then the tile; two clients showing tile 2 share one window.
  ta.table().crWindowCreate(1, 3, 64, 64);
  ta.table().crWindowTile(1, 2, 0, 0, 64, 64);
  tb.table().crWindowCreate(5, 3, 64, 64);
  tb.table().crWindowTile(5, 2, 0, 0, 64, 64);
  EXPECT_EQ(chain.windows, 1);
  // Windows of no tile are shared by id: a's window 7 and b's window 7 are one.
  ta.table().crWindowCreate(7, 3, 32, 32);
  tb.table().crWindowCreate(7, 3, 32, 32);
  ta.table().crWindowSize(7, 32, 32);
  tb.table().crWindowSize(7, 32, 32);
  EXPECT_EQ(chain.windows, 2);
  tb.table().crWindowCreate(8, 3, 32, 32);
  tb.table().crWindowSize(8, 32, 32);
  EXPECT_EQ(chain.windows, 3);
  ta.end();
  tb.end();
  scheduler.leave(a);
  scheduler.leave(b);
}

}  // namespace
}  // namespace tessera::server
