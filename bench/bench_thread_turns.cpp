// What tilesort's thread turns (spu/tilesort/thread_turns.h) add to a call: the same slot
// called directly, wrapped while one thread calls alone, and wrapped once a second thread has
// called (every call then takes its turn), timed in one process so the ratios cancel the
// machine's speed. Tests never assert on these; `valgrind --tool=callgrind` counts the
// instructions repeatably.

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#include "thread_turns.h"

namespace {

struct Count : tessera::tilesort::ThreadTurns::Target {
  long calls = 0;
  void switch_threads(std::uintptr_t, std::uintptr_t) override {}
  bool keeps_turn() const override { return false; }
};

double now() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return double(t.tv_sec) + double(t.tv_nsec) * 1e-9;
}

// The best of `reps` runs of `calls` calls, in ns per call.
double time_calls(const tessera::DispatchTable& t, long calls, int reps) {
  std::vector<double> ns;
  for (int r = 0; r < reps; ++r) {
    double t0 = now();
    for (long i = 0; i < calls; ++i) t.glVertex3f(1.0f, 2.0f, 3.0f);
    ns.push_back((now() - t0) * 1e9 / double(calls));
  }
  return *std::min_element(ns.begin(), ns.end());
}

}  // namespace

// bench_thread_turns [--calls N] [--reps N]: other arguments (bench/run.sh hands every
// benchmark the same ones) are left to the benchmarks that know them.
int main(int argc, char** argv) {
  long calls = 20'000'000;
  int reps = 5;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--calls") == 0)
      calls = std::max(1L, std::atol(argv[++i]));
    else if (std::strcmp(argv[i], "--reps") == 0)
      reps = std::max(1, std::atoi(argv[++i]));
  }
  Count count;
  tessera::DispatchTable direct{};
  direct.glVertex3f = {[](void* s, GLfloat, GLfloat, GLfloat) {
                         asm volatile("" ::: "memory");
                         ++static_cast<Count*>(s)->calls;
                       },
                       &count};
  tessera::DispatchTable wrapped = direct;
  tessera::tilesort::ThreadTurns turns;
  turns.wrap(wrapped, &count);
  double d = time_calls(direct, calls, reps);
  double alone = time_calls(wrapped, calls, reps);
  const bool was_alone = !turns.taking_turns();
  std::thread([&] { wrapped.glVertex3f(0, 0, 0); }).join();
  double taking = time_calls(wrapped, calls, reps);
  std::printf("direct slot call:            %6.2f ns/call\n", d);
  std::printf("wrapped, one thread alone:   %6.2f ns/call  (ratio %.2f)%s\n", alone, alone / d,
              was_alone ? "" : "  [no membarrier: turns from the start]");
  std::printf("wrapped, threads take turns: %6.2f ns/call  (ratio %.2f)\n", taking, taking / d);
  return count.calls > 0 ? 0 : 1;
}
