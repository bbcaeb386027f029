// The faker's hand-written half: the chain it runs, the contexts it made, the calling
// thread's current table, glXGetProcAddress, the dlopen hook for programs that open
// libGL themselves (glmark2, glretrace, piglit's waffle), and CR_FRAMES.

#include <dlfcn.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <unordered_set>

#include "faker_state.h"
#include "tessera/dispatch/command_info.h"
#include "tessera/dispatch/real_gl.h"
#include "tessera/log.h"
#include "tessera/spu/chain.h"
#include "tessera/spu/server_slots.h"

// Lets any library ask whether an address or a "system" libGL is really Tessera's faker.
extern "C" __attribute__((visibility("default"))) const char tessera_faker_marker[] =
    "Tessera faker";

namespace tessera::faker {
namespace {

// Zero-filled at load and filled by fill_no_context_table() before the program runs, so a
// new thread's tls_current can point at it from its first instruction.
DispatchTable g_no_context;

Refuser& no_context_refuser() {
  static Refuser r(
      "called with no current GL context made through Tessera (was the context created by a "
      "libGL the program opened behind the faker's back, or not made current on this "
      "thread?); the call is refused");
  return r;
}

__attribute__((constructor(101))) void fill_no_context_table() {
  no_context_refuser().fill(g_no_context);
}

// Set once a stream to a server was lost: the program's run has failed, whatever it thinks.
std::atomic<bool> g_stream_lost{false};

class FakerHost : public SpuHost {
 public:
  void enter() override { ++tls_real_depth; }
  void leave() override { --tls_real_depth; }
  std::string process_name() const override { return "faker"; }
  void stream_lost(const std::string& why) override {
    if (g_stream_lost.exchange(true)) return;
    log_error("the stream to a server was lost (" + why +
              "); what the program drew from here on is not shown, and it will exit with "
              "status 1");
  }
};

// Registered before the program's own handlers and destructors, so it runs after them: a
// program whose stream was lost exits with status 1, not the 0 it would return.
__attribute__((constructor(102))) void register_exit_status() {
  std::atexit([] {
    if (!g_stream_lost.load()) return;
    std::fflush(nullptr);
    std::_Exit(1);
  });
}

// CR_FRAMES=N: after the program's Nth swap has gone through the chain, the chain is shut
// down in order (so servers get everything) and the program ends with status 0. The swap
// slots of a copy of the chain head count; every other slot is the head's own.
struct FrameLimit {
  long limit = 0;
  std::atomic<long> swaps{0};
  decltype(DispatchTable::glXSwapBuffers) swap{};
  decltype(DispatchTable::glXSwapBuffersMscOML) swap_msc{};
  DispatchTable table{};
};

struct ChainState {
  std::once_flag once;
  FakerHost host;
  std::unique_ptr<Chain> chain;
  std::unique_ptr<FrameLimit> frames;  // null without CR_FRAMES
};

ChainState& chain_state() {
  // Never destroyed: other threads may still be calling GL while the process exits.
  static ChainState* s = new ChainState;
  return *s;
}

void count_frame() {
  FrameLimit& f = *chain_state().frames;
  if (f.swaps.fetch_add(1) + 1 != f.limit) return;
  log_info("CR_FRAMES: frame " + std::to_string(f.limit) + " done; ending the program");
  chain_state().chain->shutdown();
  // _Exit, not exit: the program's own destructors and atexit handlers could call GL into
  // the chain that was just shut down.
  std::fflush(nullptr);
  std::_Exit(g_stream_lost.load() ? 1 : 0);
}

void limit_frames(ChainState& s, long n) {
  s.frames = std::make_unique<FrameLimit>();
  FrameLimit& f = *s.frames;
  f.limit = n;
  f.table = s.chain->head();
  f.swap = f.table.glXSwapBuffers;
  f.swap_msc = f.table.glXSwapBuffersMscOML;
  f.table.glXSwapBuffers = {[](void* self, Display* dpy, GLXDrawable d) {
                              static_cast<FrameLimit*>(self)->swap(dpy, d);
                              count_frame();
                            },
                            &f};
  f.table.glXSwapBuffersMscOML = {[](void* self, Display* dpy, GLXDrawable d, int64_t target,
                                     int64_t divisor, int64_t remainder) -> int64_t {
                                    int64_t r = static_cast<FrameLimit*>(self)->swap_msc(
                                        dpy, d, target, divisor, remainder);
                                    count_frame();
                                    return r;
                                  },
                                  &f};
}

// CR_SERVER_SLOTS=DIR: the options of the first free DIR/slot-K, held until the process
// exits (server_slots.h). Taken here, at the first GLX call, so that processes that load the
// faker and never draw (a test runner, a shell) hold no slot.
std::string slot_options() {
  const char* dir = std::getenv("CR_SERVER_SLOTS");
  if (!dir || !*dir) return "";
  static ServerSlot slot;  // never released: the servers are this process's until it ends
  std::string error;
  if (!take_server_slot(dir, &slot, &error, [dir] {
        log_info(std::string("CR_SERVER_SLOTS: every slot of ") + dir + " is taken; waiting");
      })) {
    log_error("cannot take a server slot: " + error);
    std::_Exit(1);
  }
  log_info("CR_SERVER_SLOTS: " + slot.path + ": " + slot.options);
  return slot.options;
}

void load_chain() {
  ChainState& s = chain_state();
  const char* chain = std::getenv("CR_SPU_CHAIN");
  const char* env_opts = std::getenv("CR_SPU_OPTIONS");
  std::string opts = append_options(env_opts ? env_opts : "", slot_options());
  std::vector<ChainEntry> entries;
  std::string error;
  std::string dir = default_spu_dir();
  if (parse_chain_spec(chain ? chain : "passthrough", opts, &entries, &error)) {
    s.chain = Chain::load(entries, dir, s.host, &error);
  }
  if (!s.chain) {
    log_error("cannot start the SPU chain: " + error);
    std::_Exit(1);
  }
  log_info("SPU chain: " + std::string(chain ? chain : "passthrough (default)") + " from " + dir);
  std::atexit([] { chain_state().chain->shutdown(); });
  if (const char* frames = std::getenv("CR_FRAMES"); frames && *frames) {
    char* end = nullptr;
    long n = std::strtol(frames, &end, 10);
    if (*end || n < 1) {
      log_error(std::string("CR_FRAMES='") + frames +
                "' is not a frame count (a whole number >= 1; unset it to run to the end)");
      std::_Exit(1);
    }
    limit_frames(s, n);
  }
}

struct Contexts {
  std::mutex mu;
  std::unordered_set<GLXContext> ours;
};

Contexts& contexts() {
  static Contexts* c = new Contexts;
  return *c;
}

struct RealState {
  std::once_flag once;
  std::unique_ptr<RealGL> gl;
  std::atomic<void*> procs[kCommandCount] = {};
};

RealState& real_state() {
  static RealState* r = new RealState;
  return *r;
}

}  // namespace

void log_once(const std::string& key, const std::string& message) {
  static std::mutex mu;
  static std::set<std::string>* seen = new std::set<std::string>;
  std::lock_guard lock(mu);
  if (seen->insert(key).second) log_error(message);
}

constinit thread_local const DispatchTable* tls_current = &g_no_context;
constinit thread_local int tls_real_depth = 0;

const DispatchTable& chain_head() {
  ChainState& s = chain_state();
  std::call_once(s.once, load_chain);
  return s.frames ? s.frames->table : s.chain->head();
}

void* real_proc(std::size_t slot) {
  RealState& r = real_state();
  if (void* p = r.procs[slot].load(std::memory_order_acquire)) return p;
  std::call_once(r.once, [&r] {
    std::string error;
    r.gl = RealGL::open(&error);
    if (!r.gl) log_error(error);
  });
  void* p = r.gl ? r.gl->proc(kCommands[slot].name) : nullptr;
  if (!p) {
    // Only reached when the real libGL calls back into a GLX function it does not itself
    // have: there is nothing sensible to run.
    log_error(std::string("the real libGL re-entered ") + kCommands[slot].name +
              ", which it does not provide; aborting");
    std::abort();
  }
  r.procs[slot].store(p, std::memory_order_release);
  return p;
}

void on_context_created(GLXContext ctx, const char*) {
  if (!ctx) return;
  std::lock_guard lock(contexts().mu);
  contexts().ours.insert(ctx);
}

void on_context_destroyed(GLXContext ctx) {
  std::lock_guard lock(contexts().mu);
  contexts().ours.erase(ctx);
}

bool may_make_current(GLXContext ctx, const char* how) {
  if (!ctx) return true;
  {
    std::lock_guard lock(contexts().mu);
    if (contexts().ours.count(ctx)) return true;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%p", static_cast<void*>(ctx));
  log_error(std::string(how) + ": context " + buf +
            " was not created through Tessera (a libGL opened behind the faker's back?); "
            "refusing to make it current");
  return false;
}

// Each thread draws through its own table when the head SPU keeps state per thread.
const DispatchTable& chain_head_for_thread() {
  ChainState& s = chain_state();
  std::call_once(s.once, load_chain);
  return s.frames ? s.frames->table : s.chain->head_for_thread();
}

void on_make_current(Bool ok, GLXContext ctx) {
  if (!ok) return;
  tls_current = ctx ? &chain_head_for_thread() : &g_no_context;
}

__GLXextFuncPtr glXGetProcAddressARB(const GLubyte* name) {
  if (!name) return nullptr;
  const char* n = reinterpret_cast<const char*>(name);
  int slot = find_command(n);
  // cr* window-system commands have slots but no entry points: they are not GL API.
  if (slot >= 0 && kEntryPoints[slot]) return reinterpret_cast<__GLXextFuncPtr>(kEntryPoints[slot]);
  for (std::size_t i = 0; i < kUnsupportedExportCount; ++i) {
    if (!std::strcmp(kUnsupportedExports[i], n))
      return reinterpret_cast<__GLXextFuncPtr>(kUnsupportedEntryPoints[i]);
  }
  log_once(n, std::string("glXGetProcAddress: '") + n +
                  "' is not a command Tessera knows; returning NULL");
  return nullptr;
}

__GLXextFuncPtr glXGetProcAddress(const GLubyte* name) {
  return glXGetProcAddressARB(name);
}

void* unsupported_export(const char* name) {
  log_once(name, std::string(name) +
                     " is not supported by Tessera (the GL registry does not describe it); the "
                     "call does nothing");
  return nullptr;
}

}  // namespace tessera::faker

namespace {

// libGL and the libraries of glvnd a program may open for its GL functions: libOpenGL
// (desktop GL without GLX), libGLESv2 (waffle, and so piglit, finds an OpenGL ES context's
// functions there) and libEGL. The faker exports all of those names (faker_egl.cpp: EGL).
bool is_libgl_name(const char* file) {
  for (const char* n : {"libGL.so.1", "libGL.so", "libOpenGL.so.0", "libOpenGL.so",
                        "libGLESv2.so.2", "libGLESv2.so", "libEGL.so.1", "libEGL.so"})
    if (!std::strcmp(file, n)) return true;
  return false;
}

const char* self_path() {
  static std::string path = [] {
    Dl_info info;
    if (dladdr(static_cast<const void*>(tessera_faker_marker), &info) && info.dli_fname)
      return std::string(info.dli_fname);
    return std::string();
  }();
  return path.c_str();
}

}  // namespace

// Programs that dlopen libGL by name and dlsym on the handle never see preloaded symbols; hand
// them the faker instead. Full paths are left alone: that is how Tessera opens the real one.
extern "C" __attribute__((visibility("default"))) void* dlopen(const char* file, int mode) {
  using DlopenFn = void* (*)(const char*, int);
  static DlopenFn real = reinterpret_cast<DlopenFn>(dlsym(RTLD_NEXT, "dlopen"));
  if (file && is_libgl_name(file) && *self_path()) {
    tessera::log_info(std::string("dlopen(\"") + file + "\") gets Tessera's faker");
    return real(self_path(), mode);
  }
  return real(file, mode);
}
