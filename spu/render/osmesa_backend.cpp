// The osmesa backend: Mesa's off-screen interface (llvmpipe), with no display at all.
//
// What Mesa 22.3's OSMesa does and this file works around:
// - A context draws into storage of its own and copies it into the bound user buffer at
//   glFlush/glFinish. So a window's buffer holds what was last flushed into it, and the
//   pixels drawn follow the context, not the window: a second context bound to the same
//   window starts from its own storage. The window's contents are handed from context to
//   context (below, "Windows several contexts draw into"; osmesa_handover.h).
// - The framebuffer is single-buffered, but Mesa accepts GL_BACK and friends for it and
//   maps them to the one buffer. For a double-buffered window the backend keeps the other
//   buffer itself (below, "Front buffers").
// - The copy into the user buffer happens only while the default framebuffer is bound for
//   drawing, so a swap with an FBO bound unbinds it around the glFinish.

#include <GL/osmesa.h>
// After osmesa.h (which includes gl.h): glext.h needs gl.h's types.
#include <GL/glext.h>

#include <atomic>
#include <cstring>
#include <mutex>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "backend.h"
#include "osmesa_handover.h"
#include "render_spu.h"
#include "tessera/log.h"

namespace tessera::render {
namespace {

// One window-sized RGBA8 buffer, bottom row first (OSMESA_Y_UP). Shared, because a context
// keeps copying into the buffer it was bound to until it is bound to another one, even when
// the window has been resized or destroyed meanwhile.
struct Pixels {
  int width = 0, height = 0;
  std::vector<unsigned char> rgba;
};

std::shared_ptr<Pixels> new_pixels(int width, int height, std::string* error) {
  try {
    auto p = std::make_shared<Pixels>();
    p->width = width;
    p->height = height;
    p->rgba.assign(std::size_t(width) * std::size_t(height) * 4, 0);
    return p;
  } catch (const std::bad_alloc&) {
    *error = "no memory for a " + std::to_string(width) + "x" + std::to_string(height) + " window";
    return nullptr;
  }
}

class OsmesaBackend;
class OsmesaContext;

// Its contents move between the contexts that draw into it (osmesa_handover.h).
class OsmesaWindow : public BackendWindow {
 public:
  explicit OsmesaWindow(OsmesaBackend& b) : backend(b) {}
  ~OsmesaWindow() override;
  OsmesaBackend& backend;
  std::shared_ptr<Pixels> pixels;
  // The context whose own storage has the latest contents; nullptr: `pixels` and `depth`
  // have them. Read without the SPU's lock by the program's threads (catch_up).
  std::atomic<OsmesaContext*> holder{nullptr};
  std::atomic<bool> shared{false};  // a second context has drawn into it
  bool drawn = false;               // it has contents to hand over (not since a resize)
  SavedDepth depth;
};

// Front buffers. OSMesa's one colour buffer, with the context's depth, stencil and
// accumulation buffers, always holds the colour buffer the program draws to, so drawing to
// either buffer works with every other buffer the visual has, as on a GLX window. The other
// colour buffer waits in a renderbuffer of the context:
// - glDrawBuffer(GL_FRONT) on framebuffer 0 moves the back buffer's pixels out into
//   `back_rb` and the front's in from `front_rb` (two blits); GL_BACK moves them back.
// - glDrawBuffer(GL_FRONT_AND_BACK or GL_LEFT) draws into both, which OSMesa's one buffer
//   cannot: OSMesa's colour goes out into its renderbuffer and its depth and stencil into
//   `depth_rb`, and `both_fbo` (back, front, depth_rb) stands in for framebuffer 0 for
//   drawing (binding 0 and glGet of the binding and of GL_DRAW_BUFFER are translated) while
//   the program draws to both; the FBOs read from then have depth_rb too. Choosing another
//   buffer, a swap and letting go of the context move the pixels back. glAccum is refused
//   meanwhile (an FBO has no accumulation buffer).
// - Reading the buffer that is not in OSMesa's binds an FBO of that renderbuffer as the read
//   framebuffer, in place of framebuffer 0: binding 0 for reading, glGet of the read binding
//   and of GL_READ_BUFFER are translated. Depth and stencil cannot be read while it is bound.
// - A swap copies back to front. Until the program first names GL_FRONT (for drawing or
//   reading) no front is kept at all, so a program that never does pays nothing; at that
//   moment the front becomes a copy of the back buffer, which after a swap holds the frame.
// The objects have names counting down from kPrivateTop, as in the egl backend. Like the
// back buffer's pixels, the front's belong to the context.
constexpr GLuint kPrivateTop = 0xFFFFFFF0u, kPrivateBottom = 0xC0000000u;

// Windows several contexts draw into. A window's contents are in the storage of one context
// at a time, its holder (or in its pixels and saved depth, with no holder):
// - A context that binds a window held by another takes the contents: a holder current on
//   no thread is bound for a moment to save them (the window's pixels get its colour, the
//   saved depth its depth and stencil), and the taker loads them. A holder current on another
//   thread cannot be asked: the taker loads what that context last flushed (GLX leaves
//   drawing from two threads at once to the program to order, with glFinish or glXWaitGL).
// - A context that leaves its window for another one saves the window first, as its storage
//   is about to hold the other one.
// - A context still current on a window another context has taken since (a second thread's)
//   loads it again at its next drawing, clearing, reading, flush or swap (catch_up).
// A window one context draws into costs nothing of this. What is handed over is OSMesa's one
// buffer (the colour buffer selected, with depth and stencil); a double-buffered window's
// other colour buffer stays with each context, and so does accumulation.
thread_local OsmesaContext* tls_current = nullptr;  // this thread's, for catch_up

struct Front {
  GLuint front_fbo = 0, front_rb = 0, back_fbo = 0, back_rb = 0;
  GLuint both_fbo = 0, depth_rb = 0;  // for drawing to both (depth_rb: 0 without depth/stencil)
  int width = 0, height = 0;
  bool front_inside = false;       // OSMesa's buffer holds the front buffer; back_rb the back
  bool both = false;               // both colour buffers (and depth_rb) hold the window now
  bool both_selected = false;      // the program draws to GL_FRONT_AND_BACK or GL_LEFT
  GLenum read_selected = GL_BACK;  // what the program chose with glReadBuffer on framebuffer 0
  GLenum draw_selected = GL_BACK;  // what glGet(GL_DRAW_BUFFER) answers while `both`
};

class OsmesaContext : public BackendContext {
 public:
  OsmesaContext(OsmesaBackend& b, OSMesaContext c) : backend(b), ctx(c) {}
  ~OsmesaContext() override;
  OsmesaBackend& backend;
  OSMesaContext ctx;
  std::shared_ptr<Pixels> bound;
  bool warned_read = false;
  bool double_buffered = false;    // the window bound for drawing is
  unsigned visual = 0;             // the context's (its depth and stencil buffers)
  bool debug = false;              // the program asked for a debug context
  std::unique_ptr<Front> front;    // made when the program first names GL_FRONT
  OsmesaWindow* window = nullptr;  // the window its storage was last bound to
  bool is_current = false;         // on some thread
  LoadObjects load;                // made at its first load of a window
  // Only the thread that has the context current touches what follows.
  GLuint read_fbo() const {
    if (!front || !double_buffered) return 0;
    bool reads_front = front->read_selected == GL_FRONT || front->read_selected == GL_FRONT_LEFT ||
                       front->read_selected == GL_LEFT;
    if (reads_front == front->front_inside && !front->both) return 0;
    return reads_front ? front->front_fbo : front->back_fbo;
  }
};

// The GL functions the backend calls itself.
struct OwnGL {
  void (*GetIntegerv)(GLenum, GLint*) = nullptr;
  void (*BindFramebuffer)(GLenum, GLuint) = nullptr;
  void (*Finish)() = nullptr;
  void (*DrawBuffer)(GLenum) = nullptr;
  void (*ReadBuffer)(GLenum) = nullptr;
  void (*FramebufferRenderbuffer)(GLenum, GLenum, GLenum, GLuint) = nullptr;
  void (*BindRenderbuffer)(GLenum, GLuint) = nullptr;
  void (*RenderbufferStorage)(GLenum, GLenum, GLsizei, GLsizei) = nullptr;
  void (*DeleteFramebuffers)(GLsizei, const GLuint*) = nullptr;
  void (*DeleteRenderbuffers)(GLsizei, const GLuint*) = nullptr;
  void (*DrawBuffers)(GLsizei, const GLenum*) = nullptr;
  void (*BlitFramebuffer)(GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield,
                          GLenum) = nullptr;
  GLboolean (*IsEnabled)(GLenum) = nullptr;
  void (*Enable)(GLenum) = nullptr;
  void (*Disable)(GLenum) = nullptr;
};

template <class F>
void lookup(F*& fn, void* proc) {
  fn = reinterpret_cast<F*>(proc);
}

class OsmesaBackend : public Backend {
 public:
  OsmesaBackend() {
    lookup(gl_.GetIntegerv, gl_proc("glGetIntegerv"));
    lookup(gl_.BindFramebuffer, gl_proc("glBindFramebuffer"));
    lookup(gl_.Finish, gl_proc("glFinish"));
    lookup(gl_.DrawBuffer, gl_proc("glDrawBuffer"));
    lookup(gl_.ReadBuffer, gl_proc("glReadBuffer"));
    lookup(gl_.FramebufferRenderbuffer, gl_proc("glFramebufferRenderbuffer"));
    lookup(gl_.BindRenderbuffer, gl_proc("glBindRenderbuffer"));
    lookup(gl_.RenderbufferStorage, gl_proc("glRenderbufferStorage"));
    lookup(gl_.DeleteFramebuffers, gl_proc("glDeleteFramebuffers"));
    lookup(gl_.DeleteRenderbuffers, gl_proc("glDeleteRenderbuffers"));
    lookup(gl_.BlitFramebuffer, gl_proc("glBlitFramebuffer"));
    lookup(gl_.DrawBuffers, gl_proc("glDrawBuffers"));
    lookup(gl_.IsEnabled, gl_proc("glIsEnabled"));
    lookup(gl_.Enable, gl_proc("glEnable"));
    lookup(gl_.Disable, gl_proc("glDisable"));
  }

  bool ok(std::string* error) const {
    if (handover_.ok() && gl_.GetIntegerv && gl_.Finish && gl_.DrawBuffer && gl_.ReadBuffer &&
        gl_.BindFramebuffer && gl_.FramebufferRenderbuffer && gl_.BindRenderbuffer &&
        gl_.RenderbufferStorage && gl_.DeleteFramebuffers && gl_.DeleteRenderbuffers &&
        gl_.BlitFramebuffer && gl_.DrawBuffers && gl_.IsEnabled && gl_.Enable && gl_.Disable)
      return true;
    *error = "OSMesa lacks a GL function the backend needs (GL 3.0 framebuffer objects)";
    return false;
  }

  void install(DispatchTable& t) override;

  void destroy_context(OsmesaContext& c) {
    {
      std::lock_guard lock(map_mu_);
      by_osmesa_.erase(c.ctx);
      // What it held of a window and had not flushed is lost with it.
      for (OsmesaWindow* w : windows_)
        if (w->holder == &c) w->holder = nullptr;
    }
    if (tls_current == &c) tls_current = nullptr;
    // Its renderbuffers die with it, unless it shares them with another context; the few
    // kilobytes of a shared one's are left to the share group.
    OSMesaDestroyContext(c.ctx);
  }

  const std::string& description() const override { return description_; }

  void* gl_proc(const char* name) override {
    if (!names_.knows(name)) return nullptr;
    return reinterpret_cast<void*>(OSMesaGetProcAddress(name));
  }

  std::unique_ptr<BackendContext> create_context(const ContextRequest& req, BackendContext* share,
                                                 std::string* error) override {
    OSMesaContext shared = share ? static_cast<OsmesaContext*>(share)->ctx : nullptr;
    if (req.es()) {
      *error = "the osmesa backend makes no OpenGL ES contexts (the egl backend does)";
      return nullptr;
    }
    // Always the compatibility profile, which runs core-profile programs too, at the
    // highest version Mesa has (4.5) for any version asked not above it. Not core even when
    // asked: Mesa 22.3's OSMesa compiles core GLSL wrongly in a context made on another
    // thread than the first, and a second such context crashes in glLinkProgram (crserver
    // decodes each client on its own thread). The egl and glx backends honour core.
    auto attribs = [&](int major, int minor) {
      return std::vector<int>{OSMESA_FORMAT,
                              OSMESA_RGBA,
                              OSMESA_DEPTH_BITS,
                              req.visual & kVisualDepth ? 24 : 0,
                              OSMESA_STENCIL_BITS,
                              req.visual & kVisualStencil ? 8 : 0,
                              OSMESA_ACCUM_BITS,
                              req.visual & kVisualAccum ? 16 : 0,
                              OSMESA_PROFILE,
                              OSMESA_COMPAT_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION,
                              major,
                              OSMESA_CONTEXT_MINOR_VERSION,
                              minor,
                              0};
    };
    int major = req.major >= 1 ? req.major : 1,
        minor = req.major >= 1 && req.minor >= 0 ? req.minor : 0;
    OSMesaContext c = OSMesaCreateContextAttribs(attribs(major, minor).data(), shared);
    if (!c && (major != 1 || minor != 0)) {
      log_warn("render: OSMesa has no GL " + std::to_string(major) + "." + std::to_string(minor) +
               " compatibility context; using the highest version it has");
      c = OSMesaCreateContextAttribs(attribs(1, 0).data(), shared);
    }
    if (!c) {
      *error = "OSMesaCreateContextAttribs failed";
      return nullptr;
    }
    auto ctx = std::make_unique<OsmesaContext>(*this, c);
    ctx->visual = req.visual;
    ctx->debug = req.flags() & 0x1;  // GLX_CONTEXT_DEBUG_BIT_ARB
    std::lock_guard lock(map_mu_);
    by_osmesa_[c] = ctx.get();
    return ctx;
  }

  std::unique_ptr<BackendWindow> create_window(unsigned visual, int width, int height,
                                               std::string* error) override {
    auto w = std::make_unique<OsmesaWindow>(*this);
    w->pixels = new_pixels(width, height, error);
    if (!w->pixels) return nullptr;
    w->width = width;
    w->height = height;
    w->visual = visual;
    std::lock_guard lock(map_mu_);
    windows_.insert(w.get());
    return w;
  }

  bool resize_window(BackendWindow& window, int width, int height, std::string* error) override {
    auto& w = static_cast<OsmesaWindow&>(window);
    std::shared_ptr<Pixels> p = new_pixels(width, height, error);
    if (!p) return false;
    w.pixels = std::move(p);
    w.width = width;
    w.height = height;
    // Undefined contents after a resize: nothing to hand over.
    w.holder = nullptr;
    w.drawn = false;
    return true;
  }

  bool make_current(BackendContext& context, BackendWindow& draw, BackendWindow& read, bool first,
                    std::string* error) override {
    auto& c = static_cast<OsmesaContext&>(context);
    auto& w = static_cast<OsmesaWindow&>(draw);
    if (&read != &draw && !c.warned_read) {
      c.warned_read = true;
      log_warn(
          "render: the osmesa backend cannot read from another window than it draws to; "
          "reading from the draw window");
    }
    // The pixels drawn to both buffers go back to OSMesa's before it takes another buffer.
    OsmesaContext* here = current();
    if (here) leave_both(*here);
    if (here && here != &c) here->is_current = false;
    if (c.window && c.window != &w && c.window->holder == &c) {
      // Its storage is about to hold another window: the one it has goes out first.
      if (here == &c || bind_here(c)) save_contents(c, *c.window);
      c.window->holder = nullptr;
    }
    take_contents(w, c);
    Pixels& p = *w.pixels;
    if (!OSMesaMakeCurrent(c.ctx, p.rgba.data(), GL_UNSIGNED_BYTE, p.width, p.height)) {
      *error = "OSMesaMakeCurrent failed for a " + std::to_string(p.width) + "x" +
               std::to_string(p.height) + " buffer";
      return false;
    }
    OSMesaPixelStore(OSMESA_Y_UP, 1);
    c.bound = w.pixels;
    c.double_buffered = w.visual & kVisualDouble;
    c.window = &w;
    if (w.holder != &c) {
      if (w.drawn) load_contents(c, p);
      w.holder = &c;
    }
    w.drawn = true;
    c.is_current = true;
    tls_current = &c;
    // OSMesa makes no debug contexts; what a debug context adds is debug output enabled
    // from the start (KHR_debug, 6.9), which GL lets any context enable.
    if (first && c.debug) gl_.Enable(0x92E0 /* GL_DEBUG_OUTPUT */);
    if (first && c.double_buffered) {
      // A double-buffered GLX drawable starts with GL_BACK selected; Mesa maps it onto the
      // single OSMesa buffer, and programs that ask see what they expect.
      gl_.DrawBuffer(GL_BACK);
      gl_.ReadBuffer(GL_BACK);
    }
    if (c.front && c.double_buffered && (c.front->width != p.width || c.front->height != p.height))
      size_front(c, p.width, p.height);  // contents undefined, as after a resize
    if (c.front && c.double_buffered && c.front->both_selected) enter_both(c);
    update_read(c);
    return true;
  }

  void release(BackendContext& current) override {
    auto& c = static_cast<OsmesaContext&>(current);
    if (OSMesaGetCurrentContext() != c.ctx) return;
    leave_both(c);
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    // Its storage keeps the window: a context that takes the window later saves it from here.
    c.is_current = false;
    if (tls_current == &c) tls_current = nullptr;
  }

  bool swap(BackendContext* current, BackendWindow& window, png::Image* out,
            std::string* error) override {
    auto& w = static_cast<OsmesaWindow&>(window);
    if (current) {
      auto* c = static_cast<OsmesaContext*>(current);
      if (OSMesaGetCurrentContext() != c->ctx) {
        *error = "its context is no longer current on this thread (another render SPU bound one)";
        return false;
      }
      catch_up();
      if (c->front && c->double_buffered) {
        // front := back; OSMesa's buffer then holds what is shown either way.
        Front& f = *c->front;
        leave_both(*c);
        if (f.front_inside)
          blit(f, f.back_fbo, 0);
        else
          blit(f, 0, f.front_fbo);
      }
      GLint fbo = 0;
      gl_.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &fbo);
      if (fbo) gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      gl_.Finish();
      if (fbo) gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(fbo));
      if (c->front && c->double_buffered && c->front->both_selected) {
        enter_both(*c);
        update_read(*c);
      }
    }
    const Pixels& p = *w.pixels;
    try {
      *out = png::Image(static_cast<uint32_t>(p.width), static_cast<uint32_t>(p.height));
    } catch (const std::bad_alloc&) {
      *error = "no memory for a copy of the frame";
      return false;
    }
    const std::size_t stride = std::size_t(p.width) * 4;
    for (int y = 0; y < p.height; ++y)
      std::memcpy(out->pixel(0, static_cast<uint32_t>(p.height - 1 - y)), &p.rgba[y * stride],
                  stride);
    return true;
  }

 private:
  static void* proc_of(void* self, const char* name) {
    return static_cast<OsmesaBackend*>(self)->gl_proc(name);
  }

  // `c`, current here on its window, saves the window's contents (see "Windows several
  // contexts draw into"); the caller lets go of the window's holder.
  void save_contents(OsmesaContext& c, OsmesaWindow& w) {
    if (c.bound == w.pixels) handover_.save(c.visual, w.pixels->width, w.pixels->height, w.depth);
  }
  // Binds `c`, current on no thread, here to the pixels it was last bound to.
  static bool bind_here(OsmesaContext& c) {
    if (!c.bound) return false;
    Pixels& p = *c.bound;
    if (!OSMesaMakeCurrent(c.ctx, p.rgba.data(), GL_UNSIGNED_BYTE, p.width, p.height)) return false;
    OSMesaPixelStore(OSMESA_Y_UP, 1);
    return true;
  }
  // Before `c` binds `w`: the contents leave the storage of the context that has them.
  void take_contents(OsmesaWindow& w, OsmesaContext& c) {
    OsmesaContext* h = w.holder;
    if (!h || h == &c) return;
    w.shared = true;
    w.holder = nullptr;
    if (h->is_current || h->window != &w || h->bound != w.pixels) return;
    if (bind_here(*h)) save_contents(*h, w);
  }
  // `c`, current here on the window of pixels `p`, takes its contents into its storage.
  void load_contents(OsmesaContext& c, const Pixels& p) {
    if (!c.load.fbo) {
      c.load.fbo = next_name();
      c.load.color = next_name();
      c.load.depth = next_name();
    }
    const bool both = c.front && c.front->both;
    if (both) leave_both(c);
    handover_.load(c.load, c.visual, p.width, p.height, p.rgba.data(), c.window->depth);
    if (both) enter_both(c);
  }
  // On the program's thread, before a command that draws, clears, reads, flushes or swaps:
  // the window of the context current here was taken by a context of another thread since
  // this one last had its contents.
  void catch_up() {
    OsmesaContext* c = tls_current;
    if (!c || &c->backend != this || !c->window) return;
    OsmesaWindow& w = *c->window;
    if (!w.shared.load(std::memory_order_relaxed) || w.holder.load() == c || !c->bound) return;
    GLint list = 0;
    gl_.GetIntegerv(GL_LIST_INDEX, &list);
    if (list) return;  // being compiled into a display list: the upload would go in too
    w.holder = c;
    load_contents(*c, *c->bound);
  }
  template <auto Member, class R, class... A>
  static R touch(void* self, A... a) {
    auto* b = static_cast<OsmesaBackend*>(self);
    b->catch_up();
    return (b->next_.*Member)(a...);
  }
  template <auto Member, class R, class... A>
  void catch_up_before(Slot<R, A...>& slot) {
    slot = {&touch<Member, R, A...>, this};
  }

  // The context current on the calling thread, if it is one of this backend's.
  OsmesaContext* current() {
    OSMesaContext c = OSMesaGetCurrentContext();
    if (!c) return nullptr;
    std::lock_guard lock(map_mu_);
    auto it = by_osmesa_.find(c);
    return it == by_osmesa_.end() ? nullptr : it->second;
  }

  GLuint next_name() {
    GLuint n = next_private_--;
    if (next_private_ == kPrivateBottom) next_private_ = kPrivateTop;
    return n;
  }

  // Gives `c` its front buffer (it is current, drawing to a double-buffered window): a copy of
  // the back buffer, which is in OSMesa's buffer.
  Front& front_of(OsmesaContext& c) {
    if (c.front) return *c.front;
    c.front = std::make_unique<Front>();
    Front& f = *c.front;
    f.front_fbo = next_name();
    f.front_rb = next_name();
    f.back_fbo = next_name();
    f.back_rb = next_name();
    f.both_fbo = next_name();
    if (c.visual & (kVisualDepth | kVisualStencil)) f.depth_rb = next_name();
    // Until now the program has only named the back buffer.
    f.read_selected = GL_BACK;
    const Pixels& p = *c.bound;
    size_front(c, p.width, p.height);
    blit(f, 0, f.front_fbo);
    return f;
  }

  void size_front(OsmesaContext& c, int width, int height) {
    Front& f = *c.front;
    GLint rb = 0, draw = 0, read = 0;
    gl_.GetIntegerv(GL_RENDERBUFFER_BINDING, &rb);
    gl_.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
    gl_.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
    for (auto [fbo, color] :
         {std::pair{f.front_fbo, f.front_rb}, std::pair{f.back_fbo, f.back_rb}}) {
      // Binding a name never generated makes the object, as compatibility contexts allow.
      gl_.BindRenderbuffer(GL_RENDERBUFFER, color);
      gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
      gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
      gl_.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                  color);
    }
    if (f.depth_rb) {
      // The format of OSMesa's own (blits of depth and stencil need the same sizes).
      const bool depth = c.visual & kVisualDepth, stencil = c.visual & kVisualStencil;
      gl_.BindRenderbuffer(GL_RENDERBUFFER, f.depth_rb);
      gl_.RenderbufferStorage(GL_RENDERBUFFER,
                              depth && stencil ? GL_DEPTH24_STENCIL8
                              : depth          ? GL_DEPTH_COMPONENT24
                                               : GL_STENCIL_INDEX8,
                              width, height);
    }
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, f.both_fbo);
    gl_.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                f.back_rb);
    gl_.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER,
                                f.front_rb);
    const GLenum both[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl_.DrawBuffers(2, both);
    for (GLuint fbo : {f.front_fbo, f.back_fbo, f.both_fbo}) {
      gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
      if (c.visual & kVisualDepth)
        gl_.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                    f.depth_rb);
      if (c.visual & kVisualStencil)
        gl_.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                                    f.depth_rb);
    }
    gl_.BindRenderbuffer(GL_RENDERBUFFER, static_cast<GLuint>(rb));
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
    f.width = width;
    f.height = height;
  }

  // Copies every pixel of one colour buffer to another (0: OSMesa's), whatever the program's
  // bindings, scissor and buffer selections are; they are the same afterwards.
  void blit(const Front& f, GLuint from, GLuint to, GLbitfield mask = GL_COLOR_BUFFER_BIT) {
    GLint draw = 0, read = 0, draw_buffer = 0, read_buffer = 0;
    gl_.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
    gl_.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
    const bool scissor = gl_.IsEnabled(GL_SCISSOR_TEST);
    if (scissor) gl_.Disable(GL_SCISSOR_TEST);
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, to);
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, from);
    // Framebuffer 0's selections are the program's (GL_NONE would copy nothing).
    if (to == 0) {
      gl_.GetIntegerv(GL_DRAW_BUFFER, &draw_buffer);
      gl_.DrawBuffer(GL_BACK);
    }
    if (from == 0) {
      gl_.GetIntegerv(GL_READ_BUFFER, &read_buffer);
      gl_.ReadBuffer(GL_BACK);
    }
    gl_.BlitFramebuffer(0, 0, f.width, f.height, 0, 0, f.width, f.height, mask, GL_NEAREST);
    if (to == 0) gl_.DrawBuffer(static_cast<GLenum>(draw_buffer));
    if (from == 0) gl_.ReadBuffer(static_cast<GLenum>(read_buffer));
    if (scissor) gl_.Enable(GL_SCISSOR_TEST);
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
  }

  static bool names_both(GLenum buf) { return buf == GL_FRONT_AND_BACK || buf == GL_LEFT; }
  GLbitfield depth_stencil_bits(const OsmesaContext& c) const {
    return (c.visual & kVisualDepth ? GL_DEPTH_BUFFER_BIT : 0) |
           (c.visual & kVisualStencil ? GL_STENCIL_BUFFER_BIT : 0);
  }
  // From OSMesa's buffer out into both_fbo's buffers, which framebuffer 0 then stands for.
  void enter_both(OsmesaContext& c) {
    Front& f = front_of(c);
    f.both_selected = true;
    if (!f.both) {
      blit(f, 0, f.front_inside ? f.front_fbo : f.back_fbo);
      if (f.depth_rb) blit(f, 0, f.both_fbo, depth_stencil_bits(c));
      f.both = true;
      update_read(c);
    }
    if (draw_binding() == 0) gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, f.both_fbo);
  }
  // And back: OSMesa's buffer holds the window again (both_selected stays as it is).
  void leave_both(OsmesaContext& c) {
    if (!c.front || !c.front->both) return;
    Front& f = *c.front;
    if (draw_binding() == f.both_fbo) gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    blit(f, f.front_inside ? f.front_fbo : f.back_fbo, 0);
    if (f.depth_rb) blit(f, f.both_fbo, 0, depth_stencil_bits(c));
    f.both = false;
    update_read(c);
  }

  // Puts the buffer the program draws to into OSMesa's buffer (`buf`: what it selected).
  void select_draw(OsmesaContext& c, GLenum buf) {
    const bool front = buf == GL_FRONT || buf == GL_FRONT_LEFT;
    const bool back = buf == GL_BACK || buf == GL_BACK_LEFT || names_both(buf);
    if (!c.double_buffered || (!front && !back)) return;
    if (c.front && !names_both(buf)) {
      leave_both(c);
      c.front->both_selected = false;
    }
    if (!front && !c.front) return;  // nothing to move yet
    Front& f = front_of(c);
    if (front == f.front_inside) return;
    if (front) {
      blit(f, 0, f.back_fbo);
      blit(f, f.front_fbo, 0);
    } else {
      blit(f, 0, f.front_fbo);
      blit(f, f.back_fbo, 0);
    }
    f.front_inside = front;
    update_read(c);
  }

  // Binds the FBO of the buffer the program reads when that is not OSMesa's, in place of
  // framebuffer 0 (and framebuffer 0 back when it is).
  void update_read(OsmesaContext& c) {
    GLint read = 0;
    gl_.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
    const GLuint want = c.read_fbo();
    if (read != 0 && !is_private_read(c, static_cast<GLuint>(read))) return;  // the program's FBO
    if (static_cast<GLuint>(read) != want) gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, want);
  }
  bool draws_both_now(const OsmesaContext& c) const {
    GLuint both = both_fbo(c);
    return both && draw_binding() == both;
  }
  static bool is_private_read(const OsmesaContext& c, GLuint fbo) {
    return c.front && fbo != 0 && (fbo == c.front->front_fbo || fbo == c.front->back_fbo);
  }

  // The translations (see "Front buffers"); they run on the program's thread.
  static bool names_buffer(GLenum buf) {
    switch (buf) {
      case GL_FRONT:
      case GL_BACK:
      case GL_FRONT_LEFT:
      case GL_BACK_LEFT:
      case GL_LEFT:
      case GL_FRONT_AND_BACK:
        return true;
    }
    return false;
  }
  // The FBO standing in for framebuffer 0 for drawing to both buffers, or 0.
  static GLuint both_fbo(const OsmesaContext& c) {
    return c.front && c.front->both ? c.front->both_fbo : 0;
  }
  GLuint draw_binding() const {
    GLint draw = 0;
    gl_.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
    return static_cast<GLuint>(draw);
  }
  bool draws_framebuffer_zero(const OsmesaContext& c) const {
    GLuint draw = draw_binding();
    return draw == 0 || draw == both_fbo(c);
  }
  // Framebuffer 0 itself for drawing, so that GL judges a selection on it.
  void unbind_both(const OsmesaContext& c) {
    if (GLuint both = both_fbo(c); both && draw_binding() == both)
      gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  }
  // After GL took the program's selection on framebuffer 0: both buffers, or not.
  void after_select(OsmesaContext& c, GLenum first) {
    if (!c.double_buffered) return;
    if (names_both(first)) {
      enter_both(c);
      c.front->draw_selected = first;
    } else if (c.front && c.front->both) {
      enter_both(c);  // GL refused the selection: still both
    }
  }
  static void draw_buffer(void* self, GLenum buf) {
    auto* b = static_cast<OsmesaBackend*>(self);
    OsmesaContext* c = b->current();
    const bool zero = c && b->draws_framebuffer_zero(*c);
    if (zero) {
      b->select_draw(*c, buf);
      b->unbind_both(*c);
    }
    b->next_.glDrawBuffer(buf);
    if (zero) b->after_select(*c, buf);
  }
  template <auto Member>
  static void draw_buffers(void* self, GLsizei n, const GLenum* bufs) {
    auto* b = static_cast<OsmesaBackend*>(self);
    OsmesaContext* c = b->current();
    const bool zero = c && n >= 1 && bufs && b->draws_framebuffer_zero(*c);
    if (zero) {
      b->select_draw(*c, bufs[0]);
      b->unbind_both(*c);
    }
    (b->next_.*Member)(n, bufs);
    if (zero) b->after_select(*c, bufs[0]);
  }
  static void named_draw_buffer(void* self, GLuint fb, GLenum buf) {
    auto* b = static_cast<OsmesaBackend*>(self);
    OsmesaContext* c = b->current();
    if (c && fb == 0) b->select_draw(*c, buf);
    b->next_.glNamedFramebufferDrawBuffer(fb, buf);
    if (c && fb == 0) b->after_select(*c, buf);
  }
  static void named_draw_buffers(void* self, GLuint fb, GLsizei n, const GLenum* bufs) {
    auto* b = static_cast<OsmesaBackend*>(self);
    OsmesaContext* c = b->current();
    const bool zero = c && fb == 0 && n >= 1 && bufs;
    if (zero) b->select_draw(*c, bufs[0]);
    b->next_.glNamedFramebufferDrawBuffers(fb, n, bufs);
    if (zero) b->after_select(*c, bufs[0]);
  }
  // GL checks the name against framebuffer 0 itself; then the right buffer is bound.
  void select_read(OsmesaContext& c, GLenum buf) {
    if (!c.double_buffered || !names_buffer(buf)) return;
    if (!c.front && buf != GL_FRONT && buf != GL_FRONT_LEFT && buf != GL_LEFT) return;
    front_of(c).read_selected = buf;
    update_read(c);
  }
  static void read_buffer(void* self, GLenum buf) {
    auto* b = static_cast<OsmesaBackend*>(self);
    OsmesaContext* c = b->current();
    GLint read = 0;
    if (c) b->gl_.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
    const bool zero = c && (read == 0 || is_private_read(*c, static_cast<GLuint>(read)));
    if (zero && read != 0) b->gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    b->next_.glReadBuffer(buf);
    if (zero) {
      b->select_read(*c, buf);
      b->update_read(*c);
    }
  }
  static void named_read_buffer(void* self, GLuint fb, GLenum buf) {
    auto* b = static_cast<OsmesaBackend*>(self);
    b->next_.glNamedFramebufferReadBuffer(fb, buf);
    if (OsmesaContext* c = b->current(); c && fb == 0) b->select_read(*c, buf);
  }
  template <auto Member>
  static void bind_framebuffer(void* self, GLenum target, GLuint fb) {
    auto* b = static_cast<OsmesaBackend*>(self);
    (b->next_.*Member)(target, fb);
    if (fb != 0) return;
    OsmesaContext* c = b->current();
    if (!c) return;
    if (target != GL_DRAW_FRAMEBUFFER) b->update_read(*c);
    if (GLuint both = both_fbo(*c); both && target != GL_READ_FRAMEBUFFER)
      b->gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, both);
  }
  template <auto Member>
  static void delete_framebuffers(void* self, GLsizei n, const GLuint* names) {
    auto* b = static_cast<OsmesaBackend*>(self);
    (b->next_.*Member)(n, names);
    // Deleting the bound read FBO binds 0, which may mean the other buffer (and the draw FBO
    // both buffers).
    OsmesaContext* c = b->current();
    if (!c) return;
    b->update_read(*c);
    if (GLuint both = both_fbo(*c); both && b->draw_binding() == 0)
      b->gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, both);
  }
  template <class T, auto Member>
  static void get(void* self, GLenum pname, T* out) {
    auto* b = static_cast<OsmesaBackend*>(self);
    (b->next_.*Member)(pname, out);
    switch (pname) {
      case GL_DRAW_FRAMEBUFFER_BINDING:
      case GL_DRAW_BUFFER:
      case GL_DRAW_BUFFER0:
      case GL_DRAW_BUFFER1:
        if (OsmesaContext* c = b->current(); c && out && b->draws_both_now(*c)) {
          GLenum answer = pname == GL_DRAW_FRAMEBUFFER_BINDING ? 0
                          : pname == GL_DRAW_BUFFER1           ? GL_NONE
                                                               : c->front->draw_selected;
          *out = static_cast<T>(answer);
        }
        return;
    }
    if (pname != GL_READ_FRAMEBUFFER_BINDING && pname != GL_READ_BUFFER) return;
    OsmesaContext* c = b->current();
    if (!c || !out || !c->front) return;
    GLint read = 0;
    b->gl_.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
    if (!is_private_read(*c, static_cast<GLuint>(read))) return;
    *out =
        static_cast<T>(pname == GL_READ_BUFFER ? static_cast<GLint>(c->front->read_selected) : 0);
  }

  // glClearBuffer of framebuffer 0's draw buffer 0 clears every buffer it selects: while
  // both are drawn, both_fbo's two (an FBO's draw buffer 0 is one attachment; its other
  // draw buffers are GL_NONE, which clear nothing). OSMesa's one buffer is its front left
  // buffer, which GL_BACK selects for drawing but not for glClearBuffer (Mesa finds no back
  // buffer there and clears nothing): the back buffer selected, the front left is named for
  // the clear.
  template <class T, auto Member>
  static void clear_buffer(void* self, GLenum buffer, GLint drawbuffer, const T* value) {
    auto* b = static_cast<OsmesaBackend*>(self);
    b->catch_up();
    OsmesaContext* c = buffer == GL_COLOR ? b->current() : nullptr;
    if (c && b->draws_both_now(*c)) {
      if (drawbuffer != 0) return;
      (b->next_.*Member)(buffer, 0, value);
      (b->next_.*Member)(buffer, 1, value);
      return;
    }
    GLint selected = 0;
    if (c && drawbuffer == 0 && b->draw_binding() == 0)
      b->gl_.GetIntegerv(GL_DRAW_BUFFER, &selected);
    if (selected != GL_BACK && selected != GL_BACK_LEFT)
      return (b->next_.*Member)(buffer, drawbuffer, value);
    b->gl_.DrawBuffer(GL_FRONT_LEFT);
    (b->next_.*Member)(buffer, 0, value);
    b->gl_.DrawBuffer(static_cast<GLenum>(selected));
  }

  // With the other colour buffer's FBO bound for reading, framebuffer 0 is still what the
  // program reads: its attachment names (GL_FRONT_LEFT, GL_DEPTH, ...) are asked of
  // framebuffer 0 itself, whose colour buffer (GL_BACK_LEFT to OSMesa) has the same format
  // as the other one.
  template <auto Member>
  static void get_attachment(void* self, GLenum target, GLenum a, GLenum pname, GLint* params) {
    auto* b = static_cast<OsmesaBackend*>(self);
    OsmesaContext* c = b->current();
    if (c && target != GL_READ_FRAMEBUFFER && b->draws_both_now(*c)) {
      b->gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      (b->next_.*Member)(target, a, pname, params);
      b->gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, c->front->both_fbo);
      return;
    }
    GLint read = 0;
    if (c && target == GL_READ_FRAMEBUFFER) b->gl_.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
    if (read == 0 || !is_private_read(*c, static_cast<GLuint>(read)))
      return (b->next_.*Member)(target, a, pname, params);
    b->gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    (b->next_.*Member)(target, names_buffer(a) ? GL_BACK_LEFT : a, pname, params);
    b->gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
  }

  std::string description_ = "the osmesa backend (Mesa OSMesa)";
  MesaNames names_;
  OwnGL gl_;
  WindowHandover handover_{&proc_of, this};
  DispatchTable next_{};  // the slots before install() replaced any
  GLuint next_private_ = kPrivateTop;
  std::mutex map_mu_;  // by_osmesa_ is read by the translations, outside the SPU's lock
  std::unordered_map<OSMesaContext, OsmesaContext*> by_osmesa_;
  std::unordered_set<OsmesaWindow*> windows_;  // under map_mu_

  friend class OsmesaWindow;
};

OsmesaWindow::~OsmesaWindow() {
  std::lock_guard lock(backend.map_mu_);
  backend.windows_.erase(this);
  for (auto& [osmesa, c] : backend.by_osmesa_)
    if (c->window == this) c->window = nullptr;
}

OsmesaContext::~OsmesaContext() {
  backend.destroy_context(*this);
}

void OsmesaBackend::install(DispatchTable& t) {
  next_ = t;
  t.glDrawBuffer = {&draw_buffer, this};
  t.glDrawBuffers = {&draw_buffers<&DispatchTable::glDrawBuffers>, this};
  t.glDrawBuffersARB = {&draw_buffers<&DispatchTable::glDrawBuffersARB>, this};
  t.glDrawBuffersATI = {&draw_buffers<&DispatchTable::glDrawBuffersATI>, this};
  t.glNamedFramebufferDrawBuffer = {&named_draw_buffer, this};
  t.glNamedFramebufferDrawBuffers = {&named_draw_buffers, this};
  t.glReadBuffer = {&read_buffer, this};
  t.glNamedFramebufferReadBuffer = {&named_read_buffer, this};
  t.glBindFramebuffer = {&bind_framebuffer<&DispatchTable::glBindFramebuffer>, this};
  t.glBindFramebufferEXT = {&bind_framebuffer<&DispatchTable::glBindFramebufferEXT>, this};
  t.glDeleteFramebuffers = {&delete_framebuffers<&DispatchTable::glDeleteFramebuffers>, this};
  t.glDeleteFramebuffersEXT = {&delete_framebuffers<&DispatchTable::glDeleteFramebuffersEXT>, this};
  t.glGetFramebufferAttachmentParameteriv = {
      &get_attachment<&DispatchTable::glGetFramebufferAttachmentParameteriv>, this};
  t.glGetFramebufferAttachmentParameterivEXT = {
      &get_attachment<&DispatchTable::glGetFramebufferAttachmentParameterivEXT>, this};
  t.glClearBufferfv = {&clear_buffer<GLfloat, &DispatchTable::glClearBufferfv>, this};
  t.glClearBufferiv = {&clear_buffer<GLint, &DispatchTable::glClearBufferiv>, this};
  t.glClearBufferuiv = {&clear_buffer<GLuint, &DispatchTable::glClearBufferuiv>, this};
  t.glGetBooleanv = {&get<GLboolean, &DispatchTable::glGetBooleanv>, this};
  t.glGetIntegerv = {&get<GLint, &DispatchTable::glGetIntegerv>, this};
  t.glGetInteger64v = {&get<GLint64, &DispatchTable::glGetInteger64v>, this};
  t.glGetFloatv = {&get<GLfloat, &DispatchTable::glGetFloatv>, this};
  t.glGetDoublev = {&get<GLdouble, &DispatchTable::glGetDoublev>, this};
  // The first commands that draw into, clear, read or complete a window.
  catch_up_before<&DispatchTable::glBegin>(t.glBegin);
  catch_up_before<&DispatchTable::glClear>(t.glClear);
  catch_up_before<&DispatchTable::glDrawArrays>(t.glDrawArrays);
  catch_up_before<&DispatchTable::glDrawElements>(t.glDrawElements);
  catch_up_before<&DispatchTable::glDrawRangeElements>(t.glDrawRangeElements);
  catch_up_before<&DispatchTable::glDrawPixels>(t.glDrawPixels);
  catch_up_before<&DispatchTable::glBitmap>(t.glBitmap);
  catch_up_before<&DispatchTable::glCopyPixels>(t.glCopyPixels);
  catch_up_before<&DispatchTable::glReadPixels>(t.glReadPixels);
  catch_up_before<&DispatchTable::glCallList>(t.glCallList);
  catch_up_before<&DispatchTable::glCallLists>(t.glCallLists);
  catch_up_before<&DispatchTable::glFlush>(t.glFlush);
  catch_up_before<&DispatchTable::glFinish>(t.glFinish);
  catch_up_before<&DispatchTable::glCopyTexImage2D>(t.glCopyTexImage2D);
  catch_up_before<&DispatchTable::glCopyTexSubImage2D>(t.glCopyTexSubImage2D);
}

}  // namespace

std::unique_ptr<Backend> make_osmesa_backend(std::string* error) {
  auto b = std::make_unique<OsmesaBackend>();
  if (!b->ok(error)) return nullptr;
  return b;
}

}  // namespace tessera::render
