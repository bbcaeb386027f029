// Measures what one GL call costs through the faker into the null SPU, against a plain call
// into a shared library timed in the same process, so machine speed cancels out of the ratio.

#include <GL/glx.h>
#include <dlfcn.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#ifndef TESSERA_FAKER_PATH
#error "TESSERA_FAKER_PATH must name libcrfaker.so"
#endif
#ifndef TESSERA_BASELINE_PATH
#error "TESSERA_BASELINE_PATH must name the baseline library"
#endif

namespace {

using Vertex3fFn = void (*)(GLfloat, GLfloat, GLfloat);
using CreateContextFn = GLXContext (*)(Display*, XVisualInfo*, GLXContext, Bool);
using MakeCurrentFn = Bool (*)(Display*, GLXDrawable, GLXContext);
using GetCurrentContextFn = GLXContext (*)();

constexpr double kTargetRatio = 1.5;

struct Options {
  std::string faker = TESSERA_FAKER_PATH;
  std::string baseline = TESSERA_BASELINE_PATH;
  long calls = 50'000'000;
  int reps = 9;
  bool check = false;
};

[[noreturn]] void usage(const char* argv0, int status) {
  std::fprintf(status ? stderr : stdout,
               "usage: %s [--faker PATH] [--baseline PATH] [--calls N] [--reps R] [--check]\n"
               "  --check  exit 1 when the ratio is above %.1fx\n",
               argv0, kTargetRatio);
  std::exit(status);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage(argv[0], 2);
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--faker")) {
      o.faker = value();
    } else if (!std::strcmp(argv[i], "--baseline")) {
      o.baseline = value();
    } else if (!std::strcmp(argv[i], "--calls")) {
      o.calls = std::atol(value());
    } else if (!std::strcmp(argv[i], "--reps")) {
      o.reps = std::atoi(value());
    } else if (!std::strcmp(argv[i], "--check")) {
      o.check = true;
    } else if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      usage(argv[0], 0);
    } else {
      usage(argv[0], 2);
    }
  }
  if (o.calls <= 0 || o.reps <= 0) usage(argv[0], 2);
  return o;
}

void* open_or_die(const std::string& path) {
  // RTLD_GLOBAL, as LD_PRELOAD would: SPUs the faker loads may resolve symbols against it.
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (!h) {
    std::fprintf(stderr, "bench_faker_call: %s\n", dlerror());
    std::exit(2);
  }
  return h;
}

template <typename Fn>
Fn symbol_or_die(void* handle, const char* name, const std::string& path) {
  void* p = dlsym(handle, name);
  if (!p) {
    std::fprintf(stderr, "bench_faker_call: %s not found in %s\n", name, path.c_str());
    std::exit(2);
  }
  return reinterpret_cast<Fn>(p);
}

// The calling thread's CPU time: on a busy machine (CI, a parallel build) the time this thread
// spends preempted would otherwise land on whichever side happened to be running.
double thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

// One loop body for both sides, kept out of line, so the two timings differ only in the
// callee. The arguments change every call so neither side sees constant inputs.
__attribute__((noinline)) double ns_per_call(Vertex3fFn fn, long calls) {
  const double start = thread_cpu_ns();
  for (long i = 0; i < calls; ++i) {
    fn(static_cast<GLfloat>(i & 7), 1.0f, 2.0f);
  }
  return (thread_cpu_ns() - start) / static_cast<double>(calls);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);

  // The faker reads its chain when it starts up, so the variable must be set before dlopen.
  setenv("CR_SPU_CHAIN", "null", 1);
  void* faker = open_or_die(opt.faker);
  void* baseline = open_or_die(opt.baseline);

  auto create_context = symbol_or_die<CreateContextFn>(faker, "glXCreateContext", opt.faker);
  auto make_current = symbol_or_die<MakeCurrentFn>(faker, "glXMakeCurrent", opt.faker);
  auto faker_vertex = symbol_or_die<Vertex3fFn>(faker, "glVertex3f", opt.faker);
  auto base_vertex = symbol_or_die<Vertex3fFn>(baseline, "bench_vertex3f", opt.baseline);

  // The null SPU hands out fake handles, so no X display is needed for a current context.
  GLXContext ctx = create_context(nullptr, nullptr, nullptr, True);
  if (!ctx) {
    std::fprintf(stderr, "bench_faker_call: glXCreateContext returned no context\n");
    return 2;
  }
  if (!make_current(nullptr, 1, ctx)) {
    std::fprintf(stderr, "bench_faker_call: glXMakeCurrent failed\n");
    return 2;
  }
  if (auto get_current =
          reinterpret_cast<GetCurrentContextFn>(dlsym(faker, "glXGetCurrentContext"))) {
    if (get_current() != ctx) {
      std::fprintf(stderr, "bench_faker_call: the context did not become current\n");
      return 2;
    }
  }

  // Warm caches, branch predictors and lazy set-up on both paths before anything counts.
  const long warmup = std::max(1L, opt.calls / 10);
  ns_per_call(base_vertex, warmup);
  ns_per_call(faker_vertex, warmup);

  std::vector<double> base_ns, faker_ns;
  for (int r = 0; r < opt.reps; ++r) {
    // Alternating which side goes first keeps a slow drift (clock, neighbours) from favouring
    // one of them.
    if (r % 2 == 0) {
      base_ns.push_back(ns_per_call(base_vertex, opt.calls));
      faker_ns.push_back(ns_per_call(faker_vertex, opt.calls));
    } else {
      faker_ns.push_back(ns_per_call(faker_vertex, opt.calls));
      base_ns.push_back(ns_per_call(base_vertex, opt.calls));
    }
  }

  const double base = median(base_ns);
  const double fake = median(faker_ns);
  const double ratio = fake / base;
  const double base_min = *std::min_element(base_ns.begin(), base_ns.end());
  const double fake_min = *std::min_element(faker_ns.begin(), faker_ns.end());
  const bool ok = ratio <= kTargetRatio;
  std::printf("bench_faker_call: %ld calls x %d reps, thread CPU time, median (min) of reps\n",
              opt.calls, opt.reps);
  std::printf("  direct call into a shared library : %7.3f ns/call (min %.3f)\n", base, base_min);
  std::printf("  glVertex3f, faker -> null SPU     : %7.3f ns/call (min %.3f)\n", fake, fake_min);
  std::printf("  ratio faker/direct                : %7.3fx (of mins %.3fx; target <= %.1fx: %s)\n",
              ratio, fake_min / base_min, kTargetRatio, ok ? "met" : "NOT met");
  std::fflush(stdout);
  return opt.check && !ok ? 1 : 0;
}
