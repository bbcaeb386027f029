// The baseline for bench_faker_call: the cheapest call into a shared library that the compiler
// cannot remove, reached through a dlsym'd pointer exactly like the faker's entry points.

#define BENCH_EXPORT extern "C" __attribute__((visibility("default")))

BENCH_EXPORT void bench_vertex3f(float x, float y, float z) {
  // Emits no instruction, yet claims to read the arguments and touch memory, so neither this
  // body nor the caller's argument set-up can be optimised away: the cost left is the call.
  asm volatile("" : : "x"(x), "x"(y), "x"(z) : "memory");
}
