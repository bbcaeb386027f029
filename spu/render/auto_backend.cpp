// The auto backend: each context is made by the backend that can make what the program asked
// for. A compatibility context (what GLX gives by default, and the only kind with
// accumulation buffers here) is OSMesa's; a core-profile context is EGL's, since Mesa 22.3's
// OSMesa cannot make working core contexts off the process's first thread, and so is a
// context of a multisample visual, since OSMesa has no multisample buffers.
//
// Both are Mesa and share one libglapi: every GL function of either is a glapi entry point
// that dispatches to whichever Mesa context is current on the calling thread, so one table of
// OSMesa's functions serves both kinds, and a GL command costs what it costs with one backend.
// The few slots the backends translate themselves (framebuffer 0, the front buffer) go to
// the translation of the kind current on the calling thread.
//
// A window takes the storage of each kind that binds it, the osmesa kind's from the start
// and the egl kind's when a core context first binds it. The two do not share pixels: a
// compatibility and a core context drawing into one window each see only their own drawing,
// and the window shows what the kind that drew last drew.

#include <array>
#include <memory>
#include <string>

#include "backend.h"
#include "render_spu.h"
#include "tessera/command_list.h"
#include "tessera/dispatch/command_info.h"

namespace tessera::render {

namespace {

enum Kind : int { kOsmesa = 0, kEgl = 1 };

class AutoBackend;

class AutoContext : public BackendContext {
 public:
  AutoContext(AutoBackend& b, Kind k, std::unique_ptr<BackendContext> c)
      : backend(b), kind(k), inner(std::move(c)) {}
  ~AutoContext() override;
  AutoBackend& backend;
  Kind kind;
  std::unique_ptr<BackendContext> inner;
};

class AutoWindow : public BackendWindow {
 public:
  explicit AutoWindow(AutoBackend& b) : backend(b) {}
  ~AutoWindow() override;
  AutoBackend& backend;
  std::array<std::unique_ptr<BackendWindow>, 2> part;
  Kind shown = kOsmesa;  // the kind that drew into the window last
};

// What is current on this thread, as the two backends see it. Per thread, as GL's own
// current context is: only this thread's calls may look at it.
struct ThreadBinding {
  const AutoBackend* owner = nullptr;
  Kind kind = kOsmesa;
  AutoContext* ctx = nullptr;
  AutoWindow* draw = nullptr;
  AutoWindow* read = nullptr;
};
thread_local ThreadBinding tls_binding;

// A routed slot's two destinations, by kind.
struct RouteEntry {
  RawSlot by_kind[2];
};

template <class S>
struct Route;

template <class R, class... A>
struct Route<Slot<R, A...>> {
  static R call(void* self, A... a) {
    const RawSlot& s = static_cast<RouteEntry*>(self)->by_kind[tls_binding.kind];
    Slot<R, A...> inner{reinterpret_cast<typename Slot<R, A...>::Fn>(s.fn), s.self};
    return inner(a...);
  }
};

class AutoBackend : public Backend {
 public:
  AutoBackend(std::unique_ptr<Backend> osmesa, std::unique_ptr<Backend> egl)
      : osmesa_(std::move(osmesa)), egl_(std::move(egl)) {}

  ~AutoBackend() override {
    if (tls_binding.owner == this) tls_binding = {};
  }

  // Runs f (whose result tests true on success) while no context of the other kind than k
  // is bound on this thread, and binds that one again afterwards. OSMesa and the DRI driver
  // behind EGL are two copies of Mesa's core: each saves the context current on the thread
  // around work in a context of its own (a window's storage, deleting a context) and binds
  // the saved one again afterwards with its own code, which must not meet the other copy's
  // context. EGL also puts back only what it saw current, which would undo an OSMesa binding.
  template <class F>
  auto alone(Kind k, F&& f) {
    bool other = bound_other(k);
    if (other) of(tls_binding.kind).release(*tls_binding.ctx->inner);
    auto result = f();
    if (other) rebind();
    return result;
  }

  const std::string& description() const override { return description_; }

  void* gl_proc(const char* name) override { return osmesa_->gl_proc(name); }

  void install(DispatchTable& table) override {
    DispatchTable by_kind[2] = {table, table};
    osmesa_->install(by_kind[kOsmesa]);
    egl_->install(by_kind[kEgl]);
    const RawSlot* base = raw_slots(table);
    const RawSlot* o = raw_slots(by_kind[kOsmesa]);
    const RawSlot* e = raw_slots(by_kind[kEgl]);
    RawSlot* slots = raw_slots(table);
    // One out-of-line call a slot: the thousands of slots expanded inline made this the
    // slowest file of the build by far (an hour under ASan).
#define TESSERA_ROUTE_SLOT(i, name) \
  route(slots[i], base[i], o[i], e[i], reinterpret_cast<RawFn>(&Route<decltype(table.name)>::call));
    TESSERA_COMMANDS(TESSERA_ROUTE_SLOT)
#undef TESSERA_ROUTE_SLOT
  }

  // A slot either backend changed goes through `call`, which picks the thread's kind.
  [[gnu::noinline]] void route(RawSlot& slot, const RawSlot& base, const RawSlot& o,
                               const RawSlot& e, RawFn call) {
    auto same = [](const RawSlot& a, const RawSlot& b) { return a.fn == b.fn && a.self == b.self; };
    if (same(o, base) && same(e, base)) return;
    entries_.push_back(std::make_unique<RouteEntry>(RouteEntry{{o, e}}));
    slot = {call, entries_.back().get()};
  }

  std::unique_ptr<BackendContext> create_context(const ContextRequest& req, BackendContext* share,
                                                 std::string* error) override {
    // A forward-compatible context (GL 3.0 compatibility) too: OSMesa makes none, and its
    // GL_CONTEXT_FLAGS would not say what the program asked for. A debug one stays OSMesa's
    // (without the flag): glretrace asks every context for debug, and its pictures must be
    // OSMesa's, equal to the direct ones (integration.glretrace).
    const bool forward_compatible = req.flags() & 2;
    Kind k = req.core() || req.es() || forward_compatible || (req.visual & kVisualMultisample)
                 ? kEgl
                 : kOsmesa;
    BackendContext* inner_share = nullptr;
    if (share) {
      auto* s = static_cast<AutoContext*>(share);
      if (s->kind != k) {
        const char* egl_kind = "core-profile, OpenGL ES or multisample";
        *error = std::string("a ") + (k == kEgl ? egl_kind : "compatibility") +
                 " context cannot share objects with a " +
                 (k == kEgl ? "compatibility" : egl_kind) +
                 " one here: the auto backend makes them with different implementations "
                 "(osmesa and egl); render.backend=egl makes every kind with one";
        return nullptr;
      }
      inner_share = s->inner.get();
    }
    std::unique_ptr<BackendContext> c =
        alone(k, [&] { return of(k).create_context(req, inner_share, error); });
    if (!c) return nullptr;
    return std::make_unique<AutoContext>(*this, k, std::move(c));
  }

  std::unique_ptr<BackendWindow> create_window(unsigned visual, int width, int height,
                                               std::string* error) override {
    auto w = std::make_unique<AutoWindow>(*this);
    // OSMesa's windows are memory of the backend's: made without GL, whatever is bound.
    w->part[kOsmesa] = osmesa_->create_window(visual, width, height, error);
    if (!w->part[kOsmesa]) return nullptr;
    w->width = width;
    w->height = height;
    w->visual = visual;
    return w;
  }

  bool resize_window(BackendWindow& window, int width, int height, std::string* error) override {
    auto& w = static_cast<AutoWindow&>(window);
    for (Kind k : {kOsmesa, kEgl}) {
      if (w.part[k] &&
          !alone(k, [&] { return of(k).resize_window(*w.part[k], width, height, error); }))
        return false;
    }
    w.width = width;
    w.height = height;
    return true;
  }

  bool make_current(BackendContext& context, BackendWindow& draw_window, BackendWindow& read_window,
                    bool first, std::string* error) override {
    auto& c = static_cast<AutoContext&>(context);
    auto& draw = static_cast<AutoWindow&>(draw_window);
    auto& read = static_cast<AutoWindow&>(read_window);
    // The other kind's context lets go of this thread first (see alone()).
    bool switched = bound_other(c.kind);
    if (switched) of(tls_binding.kind).release(*tls_binding.ctx->inner);
    if (!part(draw, c.kind, error) || !part(read, c.kind, error) ||
        !of(c.kind).make_current(*c.inner, *draw.part[c.kind], *read.part[c.kind], first, error)) {
      if (switched) rebind();  // the binding stays as it was, as the SPU expects
      return false;
    }
    draw.shown = c.kind;
    tls_binding = {this, c.kind, &c, &draw, &read};
    return true;
  }

  void release(BackendContext& current) override {
    auto& c = static_cast<AutoContext&>(current);
    of(c.kind).release(*c.inner);
    if (tls_binding.owner == this && tls_binding.ctx == &c) tls_binding = {};
  }

  bool swap(BackendContext* current, BackendWindow& window, png::Image* out,
            std::string* error) override {
    auto& w = static_cast<AutoWindow&>(window);
    auto* c = static_cast<AutoContext*>(current);
    Kind k = c ? c->kind : w.shown;
    return alone(k,
                 [&] { return of(k).swap(c ? c->inner.get() : nullptr, *w.part[k], out, error); });
  }

  void set_title(BackendWindow& window, const std::string& title) override {
    auto& w = static_cast<AutoWindow&>(window);
    for (Kind k : {kOsmesa, kEgl})
      if (w.part[k]) of(k).set_title(*w.part[k], title);
  }

  // A window or context goes: this thread's binding no longer names it.
  void forget(const void* gone) {
    ThreadBinding& t = tls_binding;
    if (t.owner != this) return;
    if (t.ctx == gone || t.draw == gone || t.read == gone) tls_binding = {};
  }

 private:
  Backend& of(Kind k) {
    return k == kEgl ? *egl_ : *osmesa_;
  }

  bool bound_other(Kind k) const {
    const ThreadBinding& t = tls_binding;
    return t.owner == this && t.ctx && t.kind != k;
  }

  // Binds this thread's binding again, after the other kind's work or a failed switch.
  void rebind() {
    const ThreadBinding& t = tls_binding;
    if (t.owner != this || !t.ctx) return;
    std::string ignored;
    of(t.kind).make_current(*t.ctx->inner, *t.draw->part[t.kind], *t.read->part[t.kind], false,
                            &ignored);
  }

  // The caller has released any context of the other kind on this thread.
  bool part(AutoWindow& w, Kind k, std::string* error) {
    if (w.part[k]) return true;
    w.part[k] = of(k).create_window(w.visual, w.width, w.height, error);
    return w.part[k] != nullptr;
  }

  std::unique_ptr<Backend> osmesa_, egl_;
  std::string description_ =
      "the auto backend (osmesa, and egl for core profiles and multisample visuals)";
  std::vector<std::unique_ptr<RouteEntry>> entries_;
};

AutoContext::~AutoContext() {
  backend.forget(this);
  backend.alone(kind, [&] {
    inner.reset();
    return true;
  });
}

AutoWindow::~AutoWindow() {
  backend.forget(this);
  part[kOsmesa].reset();  // memory of the backend's, no GL
  backend.alone(kEgl, [&] {
    part[kEgl].reset();
    return true;
  });
}

}  // namespace

std::unique_ptr<Backend> make_auto_backend(std::string* error) {
  std::unique_ptr<Backend> osmesa = make_osmesa_backend(error);
  if (!osmesa) return nullptr;
  std::unique_ptr<Backend> egl = make_egl_backend(error);
  if (!egl) return nullptr;
  return std::make_unique<AutoBackend>(std::move(osmesa), std::move(egl));
}

}  // namespace tessera::render
