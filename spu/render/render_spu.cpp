// render: draws what reaches the end of a server-side chain. GL commands are forwarded
// untouched to the backend's GL (its functions sit directly in the slots, so a GL call costs
// what it costs in the backend); the cr* window-system commands map the client's context
// and window ids to backend objects. Options and behaviour: README.md beside this file.

#include "render_spu.h"

#include <algorithm>
#include <cinttypes>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>
#include <unordered_map>
#include <vector>

#include "backend.h"
#include "color_index_clip.h"
#include "immediate_flush.h"
#include "tessera/log.h"
#include "uniform_query.h"

namespace tessera::render {
namespace {

constexpr GLenum kGL_DOUBLEBUFFER = 0x0C32, kGL_CONTEXT_RELEASE_BEHAVIOR = 0x82FB;
// crCreateContext's profile bit for the server's own probe (dispatch/spec/overlay.toml).
constexpr GLint kProbeBit = 1 << 30;
constexpr GLenum kGL_DRAW_FRAMEBUFFER_BINDING = 0x8CA6;
constexpr GLenum kGL_FEEDBACK_BUFFER_POINTER = 0x0DF0;
constexpr GLenum kGL_SELECTION_BUFFER_POINTER = 0x0DF3;

std::string ids(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string ids(const char* fmt, ...) {
  char buf[256];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

bool size_ok(GLsizei w, GLsizei h) {
  return w >= 1 && h >= 1 && w <= kMaxWindowSize && h <= kMaxWindowSize;
}

struct FrameSettings {
  std::string dir;  // empty: no files
  std::string prefix;
  long long every = 1;
};

class RenderSpuImpl final : public RenderSpu {
 public:
  RenderSpuImpl(std::unique_ptr<Backend> backend, std::string backend_name, FrameSettings frames)
      : backend_(std::move(backend)),
        backend_name_(std::move(backend_name)),
        frames_(std::move(frames)),
        missing_("is not provided by " + backend_->description()),
        glx_("is a GLX command; a server-side chain gets the cr* window-system commands instead"),
        server_("is handled by crserver; it should not reach the render SPU") {
    missing_.fill(table);
    for (std::size_t i = 0; i < kCommandCount; ++i) {
      const CommandInfo& c = kCommands[i];
      if (c.flags & (CommandInfo::kGlx | CommandInfo::kWindowSystem)) continue;
      if (std::strncmp(c.category, "GL_CR_", 6) == 0) continue;
      forward_.procs[i] = backend_->gl_proc(c.name);
    }
    forward_.fill(table);
    auto glx = std::make_unique<DispatchTable>(), server = std::make_unique<DispatchTable>();
    glx_.fill(*glx);
    server_.fill(*server);
    RawSlot* mine = raw_slots(table);
    for (std::size_t i = 0; i < kCommandCount; ++i) {
      if (kCommands[i].flags & CommandInfo::kGlx)
        mine[i] = raw_slots(*glx)[i];
      else if (std::strncmp(kCommands[i].category, "GL_CR_", 6) == 0)
        mine[i] = raw_slots(*server)[i];
    }
    backend_->install(table);
    immediate_.install(table);

    DispatchTable& t = table;
    inner_ = t;
    t.crCreateContext = {
        [](void* s, GLuint ctx, GLuint share, GLuint visual, GLint major, GLint minor,
           GLint profile) { self(s)->create_context(ctx, share, visual, major, minor, profile); },
        this};
    t.crDestroyContext = {[](void* s, GLuint ctx) { self(s)->destroy_context(ctx); }, this};
    t.crWindowCreate = {[](void* s, GLuint w, GLuint visual, GLsizei width, GLsizei height) {
                          self(s)->create_window(w, visual, width, height);
                        },
                        this};
    t.crWindowDestroy = {[](void* s, GLuint w) { self(s)->destroy_window(w); }, this};
    t.crWindowSize = {[](void* s, GLuint w, GLsizei width, GLsizei height) {
                        self(s)->size_window(w, width, height);
                      },
                      this};
    t.crWindowTile = {[](void* s, GLuint w, GLint tile, GLint x, GLint y, GLsizei width,
                         GLsizei height) { self(s)->tile_window(w, tile, x, y, width, height); },
                      this};
    t.crMakeCurrent = {
        [](void* s, GLuint w, GLuint read, GLuint ctx) { self(s)->make_current(w, read, ctx); },
        this};
    t.crSwapBuffers = {[](void* s, GLuint w, GLuint flags) { self(s)->swap(w, flags); }, this};
    t.crReadFrame = {[](void* s, GLuint w, GLsizei width, GLsizei height, GLuint* pixels) -> GLint {
                       return self(s)->read_frame(w, width, height, pixels);
                     },
                     this};
    t.crFeedbackBuffer = {
        [](void* s, GLsizei size, GLenum type) { self(s)->feedback_buffer(size, type); }, this};
    t.crSelectBuffer = {[](void* s, GLsizei size) { self(s)->select_buffer(size); }, this};
    t.crGetUniformData = {
        [](void* s, GLuint program, GLint location, GLenum type, GLuint* data) -> GLint {
          return get_uniform_data(self(s)->inner_, program, location, type, data);
        },
        this};
    t.crGetRenderModeData = {[](void* s, GLenum mode, GLsizei count, GLuint* data) {
                               self(s)->render_mode_data(mode, count, data);
                             },
                             this};
    t.glGetBooleanv = {&get<GLboolean, &DispatchTable::glGetBooleanv>, this};
    t.glGetIntegerv = {&get<GLint, &DispatchTable::glGetIntegerv>, this};
    t.glGetFloatv = {&get<GLfloat, &DispatchTable::glGetFloatv>, this};
    t.glGetDoublev = {&get<GLdouble, &DispatchTable::glGetDoublev>, this};
    t.glDrawPixels = {[](void* s, GLsizei w, GLsizei h, GLenum format, GLenum type, const void* p) {
                        self(s)->draw_pixels_here(w, h, format, type, p);
                      },
                      this};
    t.glSelectBuffer = {[](void* s, GLsizei size, GLuint*) { self(s)->select_buffer(size); }, this};
    t.glFeedbackBuffer = {
        [](void* s, GLsizei size, GLenum type, GLfloat*) { self(s)->feedback_buffer(size, type); },
        this};
  }

  ~RenderSpuImpl() override {
    release_this_thread();
    // Bindings first: a destroyed context or window may live on only in one of them.
    current_.clear();
    contexts_.clear();
    windows_.clear();
  }

  void shutdown() override { release_this_thread(); }

  const char* backend_name() const override { return backend_name_.c_str(); }

  bool last_frame(GLuint window, png::Image* out) const override {
    std::lock_guard lock(mu_);
    auto it = windows_.find(window);
    if (it == windows_.end() || !it->second->shown) return false;
    *out = it->second->front;
    return true;
  }

  // The client's copy for the program's own window: the frame is kept at every swap, so
  // reading it costs a copy and never touches GL.
  GLint read_frame(GLuint window, GLsizei width, GLsizei height, GLuint* pixels) const {
    std::lock_guard lock(mu_);
    auto it = windows_.find(window);
    if (it == windows_.end() || !it->second->shown) return 0;
    const png::Image& f = it->second->front;
    if (width < 1 || height < 1 || f.width != std::uint32_t(width) ||
        f.height != std::uint32_t(height))
      return 0;
    std::memcpy(pixels, f.rgba.data(), f.rgba.size());
    return 1;
  }

  std::uint64_t swap_count(GLuint window) const override {
    std::lock_guard lock(mu_);
    auto it = windows_.find(window);
    return it == windows_.end() ? 0 : it->second->swaps;
  }

 private:
  struct Window;
  struct Context {
    GLuint id = 0;
    // What GL was given by glSelectBuffer and glFeedbackBuffer (or crSelectBuffer and
    // crFeedbackBuffer): it writes there at later calls (the name stack, glRenderMode), as
    // long as the context lives; the client reads it back with crGetRenderModeData.
    std::vector<GLuint> select;
    std::vector<GLfloat> feedback;
    // After the buffers, so destroyed before them: destroying a context flushes what it
    // still holds, which in feedback or selection mode writes into them.
    std::unique_ptr<BackendContext> impl;
    bool ever_current = false;
    std::thread::id current_on{};  // the default id means "not current anywhere"
    GLuint visual = 0;
    // A surfaceless binding (crMakeCurrent with window 0, EGL_KHR_surfaceless_context) is
    // one to this 1x1 window of the context's own (OSMesa binds no context without a
    // buffer); `surfaced`: bound to a real window once, where the viewport and scissor are
    // set to it.
    std::shared_ptr<Window> standin;
    bool surfaced = false;
    // Made with GLX_CONTEXT_RELEASE_BEHAVIOR_NONE_ARB (crCreateContext's flag 0x8): GL's
    // GL_CONTEXT_RELEASE_BEHAVIOR says GL_NONE (the client does not flush it when let go).
    bool release_none = false;
  };
  struct Window {
    GLuint id = 0;
    std::unique_ptr<BackendWindow> impl;
    std::uint64_t generation = 0;  // bumped at every resize
    std::uint64_t swaps = 0;
    png::Image front;  // what the last swap showed
    bool shown = false;
    bool write_failed = false;  // reported once until a write succeeds again
    GLint tile = -1;            // the mural tile it shows (crWindowTile); -1: none
  };
  // What one thread has current. It holds its objects: a context or window destroyed while
  // current stays alive until it is released, as in GLX.
  struct Binding {
    std::shared_ptr<Context> ctx;
    std::shared_ptr<Window> draw, read;
    std::uint64_t draw_generation = 0, read_generation = 0;
  };

  static RenderSpuImpl* self(void* s) { return static_cast<RenderSpuImpl*>(s); }

  void draw_pixels_here(GLsizei w, GLsizei h, GLenum format, GLenum type, const void* p) {
    int ww = 0, wh = 0;
    {
      std::lock_guard lock(mu_);
      auto cur = current_.find(std::this_thread::get_id());
      if (cur != current_.end() && cur->second.draw) {
        ww = cur->second.draw->impl->width;
        wh = cur->second.draw->impl->height;
      }
    }
    draw_pixels(inner_, ww, wh, w, h, format, type, p);
  }

  std::shared_ptr<Context> current_context() {
    std::lock_guard lock(mu_);
    auto cur = current_.find(std::this_thread::get_id());
    return cur == current_.end() ? nullptr : cur->second.ctx;
  }

  // The decoder's buffer lives only for the call that names it (it carries no results: the
  // hits and feedback values are written later), so GL gets one of the context's own instead.
  // It takes the place of the context's old one only once GL holds it (GL refuses a new buffer
  // in the middle of a selection, and keeps writing the old one).
  // A buffer the server will not give (a stream asking for gigabytes) is GL_INVALID_VALUE.
  static constexpr GLsizei kMaxRenderModeValues = 1 << 26;

  void select_buffer(GLsizei size) {
    std::shared_ptr<Context> ctx = current_context();
    if (size > kMaxRenderModeValues) size = -1;
    if (!ctx || size < 0) return inner_.glSelectBuffer(size, nullptr);  // GL's own error
    std::vector<GLuint> fresh(static_cast<std::size_t>(size));
    inner_.glSelectBuffer(size, fresh.data());
    if (!fresh.empty() && held_by_gl(kGL_SELECTION_BUFFER_POINTER, fresh.data()))
      ctx->select = std::move(fresh);
  }

  void feedback_buffer(GLsizei size, GLenum type) {
    std::shared_ptr<Context> ctx = current_context();
    if (size > kMaxRenderModeValues) size = -1;
    if (!ctx || size < 0) return inner_.glFeedbackBuffer(size, type, nullptr);
    std::vector<GLfloat> fresh(static_cast<std::size_t>(size));
    inner_.glFeedbackBuffer(size, type, fresh.data());
    if (!fresh.empty() && held_by_gl(kGL_FEEDBACK_BUFFER_POINTER, fresh.data()))
      ctx->feedback = std::move(fresh);
  }

  bool held_by_gl(GLenum pname, const void* p) {
    void* held = nullptr;
    inner_.glGetPointerv(pname, &held);
    return held == p;
  }

  void render_mode_data(GLenum mode, GLsizei count, GLuint* data) {
    std::shared_ptr<Context> c = current_context();
    if (!c || !data || count <= 0) return;
    const void* src = mode == 0x1C01 ? static_cast<const void*>(c->feedback.data())
                                     : static_cast<const void*>(c->select.data());
    std::size_t have = mode == 0x1C01 ? c->feedback.size() : c->select.size();
    std::memcpy(data, src, std::min(have, std::size_t(count)) * 4);
  }

  template <class T, auto Member>
  static void get(void* s, GLenum pname, T* out) {
    RenderSpuImpl* r = self(s);
    (r->inner_.*Member)(pname, out);
    // The backend's framebuffer is single-buffered (osmesa) or an FBO (egl); what the
    // program asks about is the window it chose.
    if (pname == kGL_DOUBLEBUFFER && out) r->fix_doublebuffer(out);
    if (pname == kGL_CONTEXT_RELEASE_BEHAVIOR && out) {
      std::shared_ptr<Context> c = r->current_context();
      if (c && c->release_none) *out = static_cast<T>(0);
    }
  }

  template <class T>
  void fix_doublebuffer(T* out) {
    std::lock_guard lock(mu_);
    auto it = current_.find(std::this_thread::get_id());
    if (it == current_.end()) return;
    GLint fbo = 0;
    inner_.glGetIntegerv(kGL_DRAW_FRAMEBUFFER_BINDING, &fbo);
    if (fbo == 0) *out = static_cast<T>(it->second.draw->impl->visual & kVisualDouble ? 1 : 0);
  }

  void create_context(GLuint id, GLuint share, GLuint visual, GLint major, GLint minor,
                      GLint profile) {
    std::string what = ids("crCreateContext(ctx %u, share %u, visual 0x%x, %d.%d, profile %d)", id,
                           share, visual, major, minor, profile);
    std::lock_guard lock(mu_);
    if (id == 0) return log_error("render: " + what + ": 0 is not a context id; ignored");
    if (contexts_.count(id))
      return log_error("render: " + what + ": context " + std::to_string(id) +
                       " exists already; ignored");
    BackendContext* shared = nullptr;
    if (share) {
      auto it = contexts_.find(share);
      if (it == contexts_.end())
        log_error("render: " + what + ": no context " + std::to_string(share) +
                  " to share with; creating it unshared");
      else
        shared = it->second->impl.get();
    }
    ContextRequest req;
    req.visual = visual;
    req.major = major;
    req.minor = minor;
    req.profile = profile;
    std::string error;
    std::unique_ptr<BackendContext> impl = backend_->create_context(req, shared, &error);
    if (!impl && (profile & kProbeBit)) {
      // The server's probe of what its backend makes (server_chain.cpp): not an error.
      probe_refused_.insert(id);
      return;
    }
    if (!impl) return log_error("render: " + what + ": " + error);
    auto c = std::make_shared<Context>();
    c->id = id;
    c->impl = std::move(impl);
    c->visual = visual;
    c->release_none = (profile >> 16) & 0x8;
    contexts_[id] = std::move(c);
  }

  void destroy_context(GLuint id) {
    std::lock_guard lock(mu_);
    // A binding that still holds it keeps it alive until it is released.
    if (!contexts_.erase(id) && !probe_refused_.erase(id))
      log_error("render: crDestroyContext(ctx " + std::to_string(id) + "): no such context");
  }

  void create_window(GLuint id, GLuint visual, GLsizei w, GLsizei h) {
    std::string what = ids("crWindowCreate(window %u, visual 0x%x, %dx%d)", id, visual, w, h);
    std::lock_guard lock(mu_);
    if (id == 0) return log_error("render: " + what + ": 0 is not a window id; ignored");
    if (windows_.count(id))
      return log_error("render: " + what + ": window " + std::to_string(id) +
                       " exists already; ignored");
    if (!size_ok(w, h))
      return log_error("render: " + what + ": a window is 1 to " + std::to_string(kMaxWindowSize) +
                       " pixels each way; ignored");
    std::string error;
    std::unique_ptr<BackendWindow> impl = backend_->create_window(visual, w, h, &error);
    if (!impl) return log_error("render: " + what + ": " + error);
    auto win = std::make_shared<Window>();
    win->id = id;
    win->impl = std::move(impl);
    backend_->set_title(*win->impl, "Tessera " + frames_.prefix + " window " + std::to_string(id));
    windows_[id] = std::move(win);
  }

  void destroy_window(GLuint id) {
    std::lock_guard lock(mu_);
    if (!windows_.erase(id))
      log_error("render: crWindowDestroy(window " + std::to_string(id) + "): no such window");
  }

  void size_window(GLuint id, GLsizei w, GLsizei h) {
    std::string what = ids("crWindowSize(window %u, %dx%d)", id, w, h);
    std::lock_guard lock(mu_);
    auto it = windows_.find(id);
    if (it == windows_.end()) return log_error("render: " + what + ": no such window");
    if (!size_ok(w, h))
      return log_error("render: " + what + ": a window is 1 to " + std::to_string(kMaxWindowSize) +
                       " pixels each way; size unchanged");
    Window& win = *it->second;
    if (win.impl->width == w && win.impl->height == h) return;
    std::string error;
    if (!backend_->resize_window(*win.impl, w, h, &error))
      return log_error("render: " + what + ": " + error + "; size unchanged");
    ++win.generation;
    // Threads that have it current elsewhere pick the new size up at their next swap or
    // make-current; this one does now, so its next command draws at the new size.
    auto cur = current_.find(std::this_thread::get_id());
    if (cur != current_.end() && (cur->second.draw == it->second || cur->second.read == it->second))
      rebind(cur->second, what);
  }

  void tile_window(GLuint id, GLint tile, GLint x, GLint y, GLsizei w, GLsizei h) {
    std::string what = ids("crWindowTile(window %u, tile %d, %d,%d %dx%d)", id, tile, x, y, w, h);
    std::lock_guard lock(mu_);
    auto it = windows_.find(id);
    if (it == windows_.end()) return log_error("render: " + what + ": no such window; ignored");
    if (tile < 0) return log_error("render: " + what + ": a tile number is 0 or more; ignored");
    if (x < 0 || y < 0)
      return log_error("render: " + what +
                       ": a tile's origin is inside the mural (x and y 0 or more); ignored");
    if (!size_ok(w, h))
      return log_error("render: " + what + ": a tile is 1 to " + std::to_string(kMaxWindowSize) +
                       " pixels each way; ignored");
    // Only the number names frames; the rectangle is checked so a confused sender is seen
    // here, at the window it confused, rather than as a wrongly assembled wall.
    it->second->tile = tile;
    backend_->set_title(*it->second->impl, "Tessera " + frames_.prefix + " tile " +
                                               std::to_string(tile) + " (window " +
                                               std::to_string(id) + ")");
  }

  // Binds `b` again so the backend sees resized windows.
  bool rebind(Binding& b, const std::string& what) {
    std::string error;
    if (!backend_->make_current(*b.ctx->impl, *b.draw->impl, *b.read->impl, false, &error)) {
      log_error("render: " + what + ": binding context " + std::to_string(b.ctx->id) +
                " to the resized window failed: " + error);
      return false;
    }
    b.draw_generation = b.draw->generation;
    b.read_generation = b.read->generation;
    return true;
  }

  void make_current(GLuint window, GLuint read, GLuint ctx) {
    std::string what = ids("crMakeCurrent(window %u, read %u, ctx %u)", window, read, ctx);
    std::lock_guard lock(mu_);
    const std::thread::id me = std::this_thread::get_id();
    auto cur = current_.find(me);
    if (ctx == 0) {
      if (cur == current_.end()) return;
      Binding old = std::move(cur->second);
      current_.erase(cur);
      backend_->release(*old.ctx->impl);
      old.ctx->current_on = {};
      return;  // `old` goes here: what was destroyed while current is freed now
    }
    auto c = contexts_.find(ctx);
    if (c == contexts_.end() && probe_refused_.count(ctx)) return;
    if (c == contexts_.end())
      return log_error("render: " + what + ": no context " + std::to_string(ctx) +
                       "; the current binding is unchanged");
    Context& context = *c->second;
    if (context.current_on != std::thread::id{} && context.current_on != me)
      return log_error("render: " + what + ": context " + std::to_string(ctx) +
                       " is current on another thread; the current binding is unchanged");
    std::shared_ptr<Window> draw, from;
    if (window == 0) {
      if (read != 0)
        return log_error("render: " + what +
                         ": a binding without a window reads from none either; the current "
                         "binding is unchanged");
      if (!context.standin) {
        std::string error;
        std::unique_ptr<BackendWindow> impl = backend_->create_window(context.visual, 1, 1, &error);
        if (!impl)
          return log_error("render: " + what + ": no stand-in for a surfaceless binding: " + error);
        context.standin = std::make_shared<Window>();
        context.standin->impl = std::move(impl);
      }
      draw = from = context.standin;
    } else {
      if (read == 0) read = window;
      auto w = windows_.find(window), r = windows_.find(read);
      if (w == windows_.end())
        return log_error("render: " + what + ": no window " + std::to_string(window) +
                         "; the current binding is unchanged");
      if (r == windows_.end())
        return log_error("render: " + what + ": no window " + std::to_string(read) +
                         " to read from; the current binding is unchanged");
      draw = w->second;
      from = r->second;
    }
    std::string error;
    const bool first = !context.ever_current;
    if (!backend_->make_current(*context.impl, *draw->impl, *from->impl, first, &error))
      return log_error("render: " + what + ": " + error);
    context.ever_current = true;
    if (window != 0 && !context.surfaced) {
      context.surfaced = true;
      // EGL_KHR_surfaceless_context: a context first made current without a surface gets
      // its viewport and scissor at its first binding with one (GL set them to the 1x1
      // stand-in).
      if (!first) {
        inner_.glViewport(0, 0, draw->impl->width, draw->impl->height);
        inner_.glScissor(0, 0, draw->impl->width, draw->impl->height);
      }
    }
    Binding next{c->second, draw, from, draw->generation, from->generation};
    Binding old;
    if (cur != current_.end()) {
      old = std::move(cur->second);
      if (old.ctx != next.ctx) old.ctx->current_on = {};
    }
    context.current_on = me;
    current_[me] = std::move(next);
  }

  void swap(GLuint window, GLuint flags) {
    std::string what = ids("crSwapBuffers(window %u, flags 0x%x)", window, flags);
    std::unique_lock lock(mu_);
    auto it = windows_.find(window);
    if (it == windows_.end()) return log_error("render: " + what + ": no such window");
    Window& win = *it->second;
    BackendContext* current = nullptr;
    auto cur = current_.find(std::this_thread::get_id());
    if (cur != current_.end() && cur->second.draw == it->second) {
      Binding& b = cur->second;
      bool fresh =
          b.draw_generation == b.draw->generation && b.read_generation == b.read->generation;
      if (fresh || rebind(b, what)) current = b.ctx->impl.get();
    }
    std::string error;
    png::Image frame;
    if (!backend_->swap(current, *win.impl, &frame, &error)) {
      log_error("render: " + what + ": reading the frame failed: " + error);
      ++win.swaps;
      return;
    }
    const std::uint64_t number = win.swaps++;
    win.front = std::move(frame);
    win.shown = true;
    if (frames_.dir.empty() || number % static_cast<std::uint64_t>(frames_.every) != 0) return;
    // Encoding takes long; other threads' window commands need not wait for it.
    png::Image copy = win.front;
    std::shared_ptr<Window> keep = it->second;
    const GLint tile = win.tile;
    lock.unlock();
    char name[64];
    if (tile >= 0)
      std::snprintf(name, sizeof name, "-tile%d-%06" PRIu64 ".png", tile, number);
    else
      std::snprintf(name, sizeof name, "-w%u-%06" PRIu64 ".png", window, number);
    std::string path = frames_.dir + "/" + frames_.prefix + name;
    bool ok = png::write(path, copy, png::Channels::kRgb, &error);
    lock.lock();
    if (!ok && !keep->write_failed) {
      log_error("render: " + what + ": writing " + path + " failed: " + error +
                " (reported once until a frame of this window is written again)");
    }
    keep->write_failed = !ok;
  }

  void release_this_thread() {
    std::lock_guard lock(mu_);
    auto cur = current_.find(std::this_thread::get_id());
    if (cur == current_.end()) return;
    Binding old = std::move(cur->second);
    current_.erase(cur);
    backend_->release(*old.ctx->impl);
    old.ctx->current_on = {};
  }

  // Declared first so it is destroyed last: every context and window is the backend's.
  std::unique_ptr<Backend> backend_;
  std::string backend_name_;
  FrameSettings frames_;
  Refuser missing_, glx_, server_;
  Forwarder forward_;
  DispatchTable inner_{};  // the slots as they were before this class overrode any
  ImmediateFlush immediate_;
  mutable std::mutex mu_;
  std::unordered_map<GLuint, std::shared_ptr<Context>> contexts_;
  // Contexts the server's probe asked for that the backend does not make (OpenGL ES on
  // osmesa): their make-current and destroy are quietly nothing.
  std::set<GLuint> probe_refused_;
  std::unordered_map<GLuint, std::shared_ptr<Window>> windows_;
  std::unordered_map<std::thread::id, Binding> current_;
};

std::unique_ptr<Spu> create(const SpuArgs& args, std::string* error) {
  const std::string& backend = args.options.get_string("backend");
  FrameSettings frames;
  frames.dir = args.options.get_string("frame_dir");
  frames.prefix = args.options.get_string("frame_prefix");
  frames.every = args.options.get_int("frame_every");
  if (frames.every < 1) {
    *error = "render: frame_every is " + std::to_string(frames.every) + "; it must be at least 1";
    return nullptr;
  }
  if (frames.prefix.find('/') != std::string::npos) {
    *error = "render: frame_prefix '" + frames.prefix + "' must not contain '/'";
    return nullptr;
  }
  if (!frames.dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(frames.dir, ec);
    if (!std::filesystem::is_directory(frames.dir, ec)) {
      *error = "render: frame_dir '" + frames.dir + "' is not a folder and cannot be made one" +
               (ec ? ": " + ec.message() : "");
      return nullptr;
    }
  }
  const std::string& display = args.options.get_string("display");
  if (!display.empty() && backend != "glx")
    log_warn("render: display '" + display + "' is only used by backend glx; backend " + backend +
             " draws without one");
  std::string why;
  std::unique_ptr<Backend> b = backend == "egl"      ? make_egl_backend(&why)
                               : backend == "glx"    ? make_glx_backend(display, &why)
                               : backend == "osmesa" ? make_osmesa_backend(&why)
                                                     : make_auto_backend(&why);
  if (!b) {
    *error = "render: backend " + backend + ": " + why;
    return nullptr;
  }
  return std::make_unique<RenderSpuImpl>(std::move(b), backend, std::move(frames));
}

const OptionSpec kOptions[] = {
    {"backend", OptionType::kEnum, "auto",
     "GL implementation: auto (osmesa for compatibility contexts, egl for core-profile ones), "
     "osmesa (Mesa off-screen), egl (Mesa EGL, surfaceless) or glx (an X window per window, "
     "drawn by the system libGL)",
     "auto|osmesa|egl|glx"},
    {"display", OptionType::kString, "", "backend glx: the X display; empty: $DISPLAY"},
    {"frame_dir", OptionType::kString, "",
     "folder for one PNG per shown frame, <prefix>-w<window>-<swap>.png, or "
     "<prefix>-tile<tile>-<swap>.png for a window given a tile by crWindowTile; empty: none"},
    {"frame_every", OptionType::kInt, "1", "write swaps 0, N, 2N, ... of each window"},
    {"frame_prefix", OptionType::kString, "frame", "how frame file names start"},
};

const SpuDescriptor kDescriptor{kSpuAbi,
                                kDispatchAbi,
                                "render",
                                "draws with Mesa (OSMesa or EGL) or the system GLX into windows "
                                "the cr* commands make; writes frames as PNG",
                                true,
                                kOptions,
                                sizeof kOptions / sizeof kOptions[0],
                                &create};

}  // namespace
}  // namespace tessera::render

TESSERA_SPU_EXPORT(tessera::render::kDescriptor)
