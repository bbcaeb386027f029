// ThreadTurns (spu/tilesort/thread_turns.h): the calls of several threads through one table
// never overlap, each runs with its own thread's binding, and a thread between glBegin and
// glEnd keeps its turn, also when a second thread first calls then.

// gtest before the dispatch headers: X11's None macro would break its types.
#include <gtest/gtest.h>

#include "thread_turns.h"

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace tessera::tilesort {
namespace {

struct Recorder : ThreadTurns::Target {
  std::atomic<int> inside{0};
  std::atomic<int> overlaps{0};
  std::atomic<int> wrong_binding{0};
  std::uintptr_t bound = 0;  // whose binding the "SPU" has, as switch_threads left it
  int switches = 0;
  bool in_begin = false;
  std::vector<char> order;  // 'A'/'B' per glVertex3f, 'e' at glEnd

  void switch_threads(std::uintptr_t, std::uintptr_t to) override {
    ++switches;
    bound = to;
  }
  bool keeps_turn() const override { return in_begin; }

  void enter() {
    if (inside.fetch_add(1) != 0) ++overlaps;
  }
  void leave() { inside.fetch_sub(1); }
};

DispatchTable recording_table(Recorder* r) {
  DispatchTable t{};
  t.glVertex3f = {[](void* s, GLfloat x, GLfloat, GLfloat) {
                    auto* r = static_cast<Recorder*>(s);
                    r->enter();
                    if (r->bound && r->bound != thread_token()) ++r->wrong_binding;
                    r->order.push_back(x > 0 ? 'A' : 'B');
                    r->leave();
                  },
                  r};
  t.glBegin = {[](void* s, GLenum) { static_cast<Recorder*>(s)->in_begin = true; }, r};
  t.glEnd = {[](void* s) {
               auto* r = static_cast<Recorder*>(s);
               r->in_begin = false;
               r->order.push_back('e');
             },
             r};
  return t;
}

TEST(ThreadTurns, OneThreadNeverSwitches) {
  Recorder r;
  DispatchTable t = recording_table(&r);
  ThreadTurns turns;
  const bool membarrier = !turns.taking_turns();
  turns.wrap(t, &r);
  for (int i = 0; i < 1000; ++i) t.glVertex3f(1, 0, 0);
  EXPECT_EQ(r.switches, 0);
  EXPECT_EQ(r.order.size(), 1000u);
  // Without membarrier every call takes its turn from the start; with it, one thread alone
  // takes none.
  EXPECT_EQ(turns.taking_turns(), !membarrier);
}

TEST(ThreadTurns, ThreadsNeverOverlapAndEachHasItsBinding) {
  Recorder r;
  DispatchTable t = recording_table(&r);
  ThreadTurns turns;
  turns.wrap(t, &r);
  constexpr int kCalls = 20000;
  std::thread a([&] {
    for (int i = 0; i < kCalls; ++i) t.glVertex3f(1, 0, 0);
  });
  std::thread b([&] {
    for (int i = 0; i < kCalls; ++i) t.glVertex3f(-1, 0, 0);
  });
  a.join();
  b.join();
  EXPECT_EQ(r.overlaps.load(), 0);
  EXPECT_EQ(r.wrong_binding.load(), 0);
  EXPECT_EQ(r.order.size(), std::size_t(2 * kCalls));
  EXPECT_TRUE(turns.taking_turns());
  EXPECT_GE(r.switches, 1);
}

TEST(ThreadTurns, AThreadBetweenBeginAndEndKeepsItsTurn) {
  Recorder r;
  DispatchTable t = recording_table(&r);
  ThreadTurns turns;
  turns.wrap(t, &r);
  std::atomic<bool> began{false};
  std::thread a([&] {
    t.glBegin(0);
    began = true;
    // B calls meanwhile; its call must wait for glEnd.
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (int i = 0; i < 3; ++i) t.glVertex3f(1, 0, 0);
    t.glEnd();
  });
  while (!began) std::this_thread::yield();
  std::thread b([&] { t.glVertex3f(-1, 0, 0); });
  a.join();
  b.join();
  EXPECT_EQ(std::string(r.order.begin(), r.order.end()), "AAAeB");
  EXPECT_EQ(r.overlaps.load(), 0);
}

}  // namespace
}  // namespace tessera::tilesort
