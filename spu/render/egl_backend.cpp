// The egl backend: Mesa's EGL on the surfaceless platform (llvmpipe), no display at all.
//
// A surfaceless context has no default framebuffer, so a window is storage the backend
// makes in a private root context: an RGBA8 renderbuffer and, when the visual asks for depth
// or stencil, a DEPTH24_STENCIL8 texture (llvmpipe cannot import a depth renderbuffer from
// an EGLImage, a depth texture it can). Both are exported as EGLImages; every client
// context that binds the window imports them into objects of its own and attaches them to
// an FBO that stands in for framebuffer 0. So a window's pixels belong to the window: any
// number of unrelated contexts draw into the same colour and depth, as clients of one
// server do into its tile.
//
// Standing in for framebuffer 0 means the commands that name it are translated while that
// FBO is bound: binding 0 binds it, glGet of the bindings says 0, GL_BACK/GL_FRONT select
// its colour attachment (and glGet gives back what the program chose), the default
// framebuffer's attachment names (GL_BACK_LEFT, GL_DEPTH, GL_COLOR, ...) become its
// attachments, and the DSA commands take 0 to mean it. The objects it uses in a client's
// name space have names counting down from kPrivateTop, which no client's counter reaches.
// (Mesa's glGen* then hands out names above the highest in use, and after the last one
// searches from 1 up, so it never returns one of these either.)
// A double-buffered window has a second colour renderbuffer, its front buffer, attached as
// COLOR_ATTACHMENT1 (the back buffer is COLOR_ATTACHMENT0): GL_FRONT and GL_FRONT_LEFT select
// it, GL_FRONT_AND_BACK and GL_LEFT select both for drawing, and a swap copies back to front
// in the root context. A single-buffered window has only the one buffer, which every name
// selects.
// Known gaps: EXT_direct_state_access commands and glGetFramebufferParameteriv are not
// translated; a program that attaches images to framebuffer 0 (an error in GL) changes the
// window's FBO; accumulation visuals are not offered.
// A multisample window's FBO has multisample renderbuffers of the context's own in place of
// the images, which hold the resolved picture (egl_multisample.h).

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "backend.h"
#include "egl_framebuffer0.h"
#include "egl_gl.h"
#include "egl_multisample.h"
#include "egl_views.h"
#include "render_spu.h"
#include "tessera/log.h"

namespace tessera::render {
namespace {

using namespace egl;

class EglBackend;

class EglWindow : public BackendWindow {
 public:
  explicit EglWindow(EglBackend& b) : backend(b) {}
  ~EglWindow() override;
  EglBackend& backend;
  std::uint64_t serial = 0;
  std::uint64_t generation = 0;  // of `store`; clients import again when it changes
  Store store;
  ContentVersion content = std::make_shared<std::atomic<std::uint64_t>>(0);
};

class EglContext : public BackendContext, public ContextViews {
 public:
  EglContext(EglBackend& b, EGLContext c) : backend(b), ctx(c) {}
  ~EglContext() override;
  EglBackend& backend;
  EGLContext ctx;
  // A core profile refuses names GL did not make; its views' objects are generated (the
  // client's names come from the server there too, so they cannot meet).
  bool core = false;
};

class EglBackend : public Backend {
 public:
  ~EglBackend() override {
    // Every context and window is gone (the SPU destroys them first). The display is
    // shared by every user of EGL in the process, so it is not terminated.
    if (root_ != EGL_NO_CONTEXT) {
      if (eglGetCurrentContext() == root_)
        eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(dpy_, root_);
    }
  }

  bool init(std::string* error) {
    dpy_ = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (dpy_ == EGL_NO_DISPLAY) return fail(error, "no EGL display for the surfaceless platform");
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy_, &major, &minor)) return fail(error, "eglInitialize failed");
    const char* ext = eglQueryString(dpy_, EGL_EXTENSIONS);
    for (const char* need : {"EGL_KHR_surfaceless_context", "EGL_KHR_no_config_context",
                             "EGL_KHR_gl_renderbuffer_image", "EGL_KHR_gl_texture_2D_image"}) {
      if (!ext || !has_word(ext, need))
        return fail(error, std::string("the EGL display lacks ") + need);
    }
    create_image_ =
        reinterpret_cast<PFNEGLCREATEIMAGEKHRPROC>(eglGetProcAddress("eglCreateImageKHR"));
    destroy_image_ =
        reinterpret_cast<PFNEGLDESTROYIMAGEKHRPROC>(eglGetProcAddress("eglDestroyImageKHR"));
    if (!create_image_ || !destroy_image_) return fail(error, "no eglCreateImageKHR");
    if (!load_gl()) return fail(error, "Mesa's EGL lacks a GL function the backend needs");
    std::string why;
    root_ = new_context(EGL_NO_CONTEXT, 1, 0, false, 0, &why);
    if (root_ == EGL_NO_CONTEXT) return fail(error, "no root context: " + why);
    {
      Root root(*this);
      if (root.ok()) gl_.GetIntegerv(kMAX_SAMPLES, &max_samples_);
    }
    description_ = "the egl backend (Mesa EGL " + std::to_string(major) + "." +
                   std::to_string(minor) + ", surfaceless)";
    return true;
  }

  const std::string& description() const override { return description_; }

  void* gl_proc(const char* name) override {
    if (!names_.knows(name)) return nullptr;
    return reinterpret_cast<void*>(eglGetProcAddress(name));
  }

  void install(DispatchTable& t) override;

  std::unique_ptr<BackendContext> create_context(const ContextRequest& req, BackendContext* share,
                                                 std::string* error) override {
    EGLContext shared = share ? static_cast<EglContext*>(share)->ctx : EGL_NO_CONTEXT;
    if (req.es()) return create_es_context(req, shared, error);
    int major = req.major >= 1 ? req.major : 1;
    int minor = req.major >= 1 && req.minor >= 0 ? req.minor : 0;
    if (req.core()) major = req.core_major(), minor = req.core_minor();
    EGLContext c = new_context(shared, major, minor, req.core(), req.flags(), error);
    // The lowest version of the profile asked for, which Mesa answers with its highest.
    const int low_major = req.core() ? 3 : 1, low_minor = req.core() ? 2 : 0;
    if (c == EGL_NO_CONTEXT && (major != low_major || minor != low_minor)) {
      log_warn("render: EGL has no GL " + std::to_string(major) + "." + std::to_string(minor) +
               (req.core() ? " core profile" : " compatibility") +
               " context; using the highest version it has");
      c = new_context(shared, low_major, low_minor, req.core(), req.core() ? req.flags() : 0,
                      error);
    }
    if (c == EGL_NO_CONTEXT) return nullptr;
    auto ctx = std::make_unique<EglContext>(*this, c);
    // Mesa makes a forward-compatible context without the names GL did not generate, too.
    ctx->core = req.core() || (req.flags() & 2);
    std::lock_guard lock(map_mu_);
    by_egl_[c] = ctx.get();
    return ctx;
  }

  // Mesa gives the highest ES version it has for any not above it; its ES objects are named
  // as a compatibility context's (glBindTexture of an unused name makes the object).
  std::unique_ptr<BackendContext> create_es_context(const ContextRequest& req, EGLContext shared,
                                                    std::string* error) {
    eglBindAPI(EGL_OPENGL_ES_API);
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                              req.major,
                              EGL_CONTEXT_MINOR_VERSION,
                              req.minor,
                              EGL_CONTEXT_FLAGS_KHR,
                              req.flags() & 1,
                              EGL_NONE};
    EGLContext c = eglCreateContext(dpy_, EGL_NO_CONFIG_KHR, shared, attribs);
    EGLint why = eglGetError();
    eglBindAPI(EGL_OPENGL_API);
    if (c == EGL_NO_CONTEXT) {
      *error = "eglCreateContext made no OpenGL ES " + std::to_string(req.major) + "." +
               std::to_string(req.minor) + " context (0x" + hex(why) + ")";
      return nullptr;
    }
    auto ctx = std::make_unique<EglContext>(*this, c);
    std::lock_guard lock(map_mu_);
    by_egl_[c] = ctx.get();
    return ctx;
  }

  std::unique_ptr<BackendWindow> create_window(unsigned visual, int width, int height,
                                               std::string* error) override {
    if (visual & kVisualAccum)
      log_warn("render: the egl backend has no accumulation buffers; the window gets none");
    auto w = std::make_unique<EglWindow>(*this);
    w->visual = visual;
    if (!make_store(visual, width, height, &w->store, error)) return nullptr;
    w->width = width;
    w->height = height;
    w->serial = ++last_serial_;
    live_.insert(w->serial);
    return w;
  }

  bool resize_window(BackendWindow& window, int width, int height, std::string* error) override {
    auto& w = static_cast<EglWindow&>(window);
    Store fresh;
    if (!make_store(w.visual, width, height, &fresh, error)) return false;
    // Contexts that imported the old images keep that storage until they import again.
    drop_store(w.store);
    w.store = fresh;
    ++w.generation;
    w.width = width;
    w.height = height;
    return true;
  }

  bool make_current(BackendContext& context, BackendWindow& draw_window, BackendWindow& read_window,
                    bool first, std::string* error) override {
    auto& c = static_cast<EglContext&>(context);
    auto& draw = static_cast<EglWindow&>(draw_window);
    auto& read = static_cast<EglWindow&>(read_window);
    eglBindAPI(EGL_OPENGL_API);
    if (EglContext* prev = ours(eglGetCurrentContext())) {
      if (prev != &c || prev->draw_serial != draw.serial) resolve_drawn(*prev);
      // llvmpipe rasterizes each context on threads of its own: what the outgoing context
      // drew into a window must be complete before another context draws into or reads it.
      if (prev != &c && (prev->draw_serial == draw.serial || prev->draw_serial == read.serial))
        gl_.Finish();
    }
    EGLContext before = eglGetCurrentContext();
    if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, c.ctx))
      return fail(error, "eglMakeCurrent failed (0x" + hex(eglGetError()) + ")");
    forget_dead_views(c);
    View* dv = view(c, draw);
    View* rv = dv ? view(c, read) : nullptr;
    if (!dv || !rv) {
      eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, before);  // the binding stays as it was
      return fail(error, "the window's FBO is not complete in this context");
    }
    for (View* v : {dv, rv})
      if (v->samples && v->ms.content != v->ms.window->load()) load_samples(gl_, v->ms);
    // Framebuffer 0 (or the FBO standing in for the previous window) moves to this window;
    // an FBO of the program's own stays bound.
    GLint bound = 0;
    gl_.GetIntegerv(kDRAW_FRAMEBUFFER_BINDING, &bound);
    if (bound == 0 || c.view_of(bound)) gl_.BindFramebuffer(kDRAW_FRAMEBUFFER, dv->fbo);
    gl_.GetIntegerv(kREAD_FRAMEBUFFER_BINDING, &bound);
    if (bound == 0 || c.view_of(bound)) gl_.BindFramebuffer(kREAD_FRAMEBUFFER, rv->fbo);
    c.draw_fbo = dv->fbo;
    c.read_fbo = rv->fbo;
    c.draw_serial = draw.serial;
    c.read_serial = read.serial;
    if (first) {
      // What binding a window does to a fresh context in GLX.
      gl_.Viewport(0, 0, draw.width, draw.height);
      gl_.Scissor(0, 0, draw.width, draw.height);
    }
    return true;
  }

  void release(BackendContext& current) override {
    auto& c = static_cast<EglContext&>(current);
    eglBindAPI(EGL_OPENGL_API);
    if (eglGetCurrentContext() != c.ctx) return;
    resolve_drawn(c);
    gl_.Finish();  // the window may be drawn next by a context on another thread
    eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }

  bool swap(BackendContext* current, BackendWindow& window, png::Image* out,
            std::string* error) override {
    auto& w = static_cast<EglWindow&>(window);
    eglBindAPI(EGL_OPENGL_API);
    View* samples = nullptr;  // the current context's view, when its window is multisample
    if (current) {
      auto* c = static_cast<EglContext*>(current);
      if (eglGetCurrentContext() != c->ctx)
        return fail(error,
                    "its context is no longer current on this thread (another render SPU bound "
                    "one)");
      if (auto it = c->views.find(w.serial); it != c->views.end() && it->second.samples) {
        samples = &it->second;
        resolve_samples(gl_, samples->ms);
      }
      gl_.Finish();
    }
    std::vector<unsigned char> rows;
    try {
      rows.resize(std::size_t(w.width) * std::size_t(w.height) * 4);
      *out = png::Image(static_cast<uint32_t>(w.width), static_cast<uint32_t>(w.height));
    } catch (const std::bad_alloc&) {
      return fail(error, "no memory for a copy of the frame");
    }
    {
      // The root context's pixel-store and pixel-transfer state are the defaults, whatever
      // the program has set in its own.
      Root root(*this);
      if (!root.ok()) return fail(error, "the root context cannot be made current");
      gl_.BindFramebuffer(kFRAMEBUFFER, w.store.fbo);
      if (w.store.front) {
        // The root context's scissor test is off: the whole back buffer is shown.
        gl_.ReadBuffer(kCOLOR_ATTACHMENT0);
        gl_.DrawBuffer(kCOLOR_ATTACHMENT1);
        gl_.BlitFramebuffer(0, 0, w.width, w.height, 0, 0, w.width, w.height, kCOLOR_BUFFER_BIT,
                            kNEAREST);
        gl_.ReadBuffer(kCOLOR_ATTACHMENT1);
      }
      gl_.ReadPixels(0, 0, w.width, w.height, kRGBA, kUNSIGNED_BYTE, rows.data());
      // Other contexts read the front through images of their own.
      if (w.store.front) gl_.Finish();
    }
    if (w.store.front) {
      w.content->fetch_add(1);
      if (samples) load_samples(gl_, samples->ms, true);
    }
    const std::size_t stride = std::size_t(w.width) * 4;
    for (int y = 0; y < w.height; ++y)
      std::memcpy(out->pixel(0, static_cast<uint32_t>(w.height - 1 - y)), &rows[y * stride],
                  stride);
    return true;
  }

  // Called by the objects' destructors.
  void destroy_window(EglWindow& w) {
    drop_store(w.store);
    live_.erase(w.serial);
  }
  void destroy_context(EglContext& c) {
    {
      std::lock_guard lock(map_mu_);
      by_egl_.erase(c.ctx);
    }
    eglBindAPI(EGL_OPENGL_API);
    if (!c.views.empty()) {
      // Renderbuffers and textures live on in a share group; the SPU destroys a context only
      // when it is current nowhere, so it can be made current here to delete them.
      EGLContext prev = eglGetCurrentContext();
      if (eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, c.ctx)) {
        for (auto& [serial, v] : c.views) delete_view(v);
        eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, prev);
      }
    }
    eglDestroyContext(dpy_, c.ctx);
  }

 private:
  // Makes the root context current for its lifetime, then puts back what was.
  class Root {
   public:
    explicit Root(EglBackend& b) : b_(b), prev_(eglGetCurrentContext()) {
      ok_ = eglMakeCurrent(b_.dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, b_.root_);
    }
    ~Root() { eglMakeCurrent(b_.dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, prev_); }
    bool ok() const { return ok_; }

   private:
    EglBackend& b_;
    EGLContext prev_;
    bool ok_ = false;
  };

  static bool fail(std::string* error, std::string message) {
    *error = std::move(message);
    return false;
  }
  static std::string hex(unsigned v) {
    char b[16];
    std::snprintf(b, sizeof b, "%x", v);
    return b;
  }
  static bool has_word(const char* list, const char* word) {
    std::size_t n = std::strlen(word);
    for (const char* p = std::strstr(list, word); p; p = std::strstr(p + 1, word))
      if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
  }

  // An int, not a bool: load_gl() ands them bitwise so that every one is loaded, and clang
  // warns of bitwise operators on bools.
  template <class F>
  int load(F*& fn, const char* name) {
    fn = reinterpret_cast<F*>(eglGetProcAddress(name));
    return fn != nullptr ? 1 : 0;
  }
  bool load_gl() {
    OwnGL& g = gl_;
    return 0 !=
           (load(g.GetIntegerv, "glGetIntegerv") & load(g.BindFramebuffer, "glBindFramebuffer") &
            load(g.GenFramebuffers, "glGenFramebuffers") &
            load(g.DeleteFramebuffers, "glDeleteFramebuffers") &
            load(g.FramebufferRenderbuffer, "glFramebufferRenderbuffer") &
            load(g.FramebufferTexture2D, "glFramebufferTexture2D") &
            load(g.CheckFramebufferStatus, "glCheckFramebufferStatus") &
            load(g.BindRenderbuffer, "glBindRenderbuffer") &
            load(g.GenRenderbuffers, "glGenRenderbuffers") &
            load(g.DeleteRenderbuffers, "glDeleteRenderbuffers") &
            load(g.RenderbufferStorage, "glRenderbufferStorage") &
            load(g.RenderbufferStorageMultisample, "glRenderbufferStorageMultisample") &
            load(g.BindTexture, "glBindTexture") & load(g.GenTextures, "glGenTextures") &
            load(g.DeleteTextures, "glDeleteTextures") & load(g.TexParameteri, "glTexParameteri") &
            load(g.TexImage2D, "glTexImage2D") &
            load(g.EGLImageTargetRenderbufferStorageOES, "glEGLImageTargetRenderbufferStorageOES") &
            load(g.EGLImageTargetTexture2DOES, "glEGLImageTargetTexture2DOES") &
            load(g.ReadPixels, "glReadPixels") & load(g.ReadBuffer, "glReadBuffer") &
            load(g.DrawBuffer, "glDrawBuffer") & load(g.DrawBuffers, "glDrawBuffers") &
            load(g.BlitFramebuffer, "glBlitFramebuffer") & load(g.Viewport, "glViewport") &
            load(g.Scissor, "glScissor") & load(g.ClearColor, "glClearColor") &
            load(g.Clear, "glClear") & load(g.Finish, "glFinish") &
            load(g.IsEnabled, "glIsEnabled") & load(g.Enablei, "glEnablei") &
            load(g.Disablei, "glDisablei"));
  }

  EGLContext new_context(EGLContext share, int major, int minor, bool core, int flags,
                         std::string* error) {
    eglBindAPI(EGL_OPENGL_API);
    // The compatibility profile unless the program asked for core (ContextRequest::core);
    // Mesa gives the highest version it has for any version asked not above it. The flags
    // (debug, forward-compatible, robust access) have GLX's bits.
    const EGLint attribs[] = {
        EGL_CONTEXT_MAJOR_VERSION,
        major,
        EGL_CONTEXT_MINOR_VERSION,
        minor,
        EGL_CONTEXT_OPENGL_PROFILE_MASK,
        core ? EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT : EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT,
        EGL_CONTEXT_FLAGS_KHR,
        flags,
        EGL_NONE};
    EGLContext c = eglCreateContext(dpy_, EGL_NO_CONFIG_KHR, share, attribs);
    if (c == EGL_NO_CONTEXT) *error = "eglCreateContext failed (0x" + hex(eglGetError()) + ")";
    return c;
  }

  EglContext* ours(EGLContext c) {
    if (c == EGL_NO_CONTEXT) return nullptr;
    std::lock_guard lock(map_mu_);
    auto it = by_egl_.find(c);
    return it == by_egl_.end() ? nullptr : it->second;
  }

  bool make_store(unsigned visual, int width, int height, Store* s, std::string* error) {
    eglBindAPI(EGL_OPENGL_API);
    Root root(*this);
    if (!root.ok()) return fail(error, "the root context cannot be made current");
    const bool ds = visual & (kVisualDepth | kVisualStencil);
    gl_.GenRenderbuffers(1, &s->color);
    gl_.BindRenderbuffer(kRENDERBUFFER, s->color);
    gl_.RenderbufferStorage(kRENDERBUFFER, kRGBA8, width, height);
    gl_.GenFramebuffers(1, &s->fbo);
    gl_.BindFramebuffer(kFRAMEBUFFER, s->fbo);
    gl_.FramebufferRenderbuffer(kFRAMEBUFFER, kCOLOR_ATTACHMENT0, kRENDERBUFFER, s->color);
    const bool front = visual & kVisualDouble;
    if (front) {
      gl_.GenRenderbuffers(1, &s->front);
      gl_.BindRenderbuffer(kRENDERBUFFER, s->front);
      gl_.RenderbufferStorage(kRENDERBUFFER, kRGBA8, width, height);
      gl_.FramebufferRenderbuffer(kFRAMEBUFFER, kCOLOR_ATTACHMENT1, kRENDERBUFFER, s->front);
      const GLenum both[] = {kCOLOR_ATTACHMENT0, kCOLOR_ATTACHMENT1};
      gl_.DrawBuffers(2, both);
    }
    if (ds) {
      gl_.GenTextures(1, &s->depth);
      gl_.BindTexture(kTEXTURE_2D, s->depth);
      gl_.TexParameteri(kTEXTURE_2D, kTEXTURE_MIN_FILTER, kNEAREST);
      gl_.TexImage2D(kTEXTURE_2D, 0, kDEPTH24_STENCIL8, width, height, 0, kDEPTH_STENCIL,
                     kUNSIGNED_INT_24_8, nullptr);
      gl_.FramebufferTexture2D(kFRAMEBUFFER, kDEPTH_ATTACHMENT, kTEXTURE_2D, s->depth, 0);
      gl_.FramebufferTexture2D(kFRAMEBUFFER, kSTENCIL_ATTACHMENT, kTEXTURE_2D, s->depth, 0);
    }
    if (gl_.CheckFramebufferStatus(kFRAMEBUFFER) != kFRAMEBUFFER_COMPLETE) {
      drop_store_current(*s);
      return fail(error, "cannot make a " + std::to_string(width) + "x" + std::to_string(height) +
                             " window (out of memory?)");
    }
    // New storage is cleared so a window starts the same every time; GL leaves it undefined.
    gl_.ClearColor(0, 0, 0, 0);
    gl_.Clear(kCOLOR_BUFFER_BIT | (ds ? kDEPTH_BUFFER_BIT | kSTENCIL_BUFFER_BIT : 0));
    gl_.Finish();
    s->color_image =
        create_image_(dpy_, root_, EGL_GL_RENDERBUFFER_KHR,
                      reinterpret_cast<EGLClientBuffer>(std::uintptr_t{s->color}), nullptr);
    if (front)
      s->front_image =
          create_image_(dpy_, root_, EGL_GL_RENDERBUFFER_KHR,
                        reinterpret_cast<EGLClientBuffer>(std::uintptr_t{s->front}), nullptr);
    if (ds) {
      const EGLint level[] = {EGL_GL_TEXTURE_LEVEL_KHR, 0, EGL_NONE};
      s->depth_image =
          create_image_(dpy_, root_, EGL_GL_TEXTURE_2D_KHR,
                        reinterpret_cast<EGLClientBuffer>(std::uintptr_t{s->depth}), level);
    }
    if (s->color_image == EGL_NO_IMAGE_KHR || (ds && s->depth_image == EGL_NO_IMAGE_KHR) ||
        (front && s->front_image == EGL_NO_IMAGE_KHR)) {
      EGLint e = eglGetError();
      drop_store_current(*s);
      return fail(error, "eglCreateImageKHR failed (0x" + hex(e) + ")");
    }
    return true;
  }

  void drop_store(Store& s) {
    eglBindAPI(EGL_OPENGL_API);
    Root root(*this);
    if (root.ok()) drop_store_current(s);
  }
  // With the root context current.
  void drop_store_current(Store& s) {
    if (s.color_image != EGL_NO_IMAGE_KHR) destroy_image_(dpy_, s.color_image);
    if (s.depth_image != EGL_NO_IMAGE_KHR) destroy_image_(dpy_, s.depth_image);
    if (s.front_image != EGL_NO_IMAGE_KHR) destroy_image_(dpy_, s.front_image);
    if (s.front) gl_.DeleteRenderbuffers(1, &s.front);
    if (s.fbo) gl_.DeleteFramebuffers(1, &s.fbo);
    if (s.color) gl_.DeleteRenderbuffers(1, &s.color);
    if (s.depth) gl_.DeleteTextures(1, &s.depth);
    s = Store{};
  }

  // The client context's view of `w` (the context is current), importing the window's
  // current images when the view is new or the window was resized.
  View* view(EglContext& c, EglWindow& w) {
    auto [it, fresh] = c.views.try_emplace(w.serial);
    View& v = it->second;
    if (fresh) {
      // The window's storage has a front and a depth/stencil buffer as make_store gives them.
      const bool double_buffered = w.visual & kVisualDouble,
                 ds = w.visual & (kVisualDepth | kVisualStencil);
      v.samples = std::min(visual_samples(w.visual), static_cast<int>(max_samples_));
      MultisampleView& ms = v.ms;
      // A core profile refuses names GL did not make; elsewhere they count down.
      auto name = [&](void (*gen)(GLsizei, GLuint*)) {
        GLuint n = 0;
        if (c.core)
          gen(1, &n);
        else
          n = next_name();
        return n;
      };
      v.fbo = name(gl_.GenFramebuffers);
      v.color = name(gl_.GenRenderbuffers);
      v.depth = name(gl_.GenTextures);
      v.front = name(gl_.GenRenderbuffers);
      if (v.samples) {
        ms.color = name(gl_.GenRenderbuffers);
        if (double_buffered) ms.front = name(gl_.GenRenderbuffers);
        if (ds) ms.depth = name(gl_.GenRenderbuffers);
        ms.samples_fbo = name(gl_.GenFramebuffers);
        ms.images_fbo = name(gl_.GenFramebuffers);
      }
      ms.window = w.content;
      v.draw_buffer = v.read_buffer = w.visual & kVisualDouble ? kBACK : kFRONT;
      v.has_depth = w.visual & kVisualDepth;
      v.has_stencil = w.visual & kVisualStencil;
    }
    if (v.generation == w.generation) return &v;
    // Binding the objects to import them changes the program's bindings; they are put back.
    GLint rb = 0, tex = 0, draw = 0;
    gl_.GetIntegerv(kRENDERBUFFER_BINDING, &rb);
    gl_.GetIntegerv(kTEXTURE_BINDING_2D, &tex);
    gl_.GetIntegerv(kDRAW_FRAMEBUFFER_BINDING, &draw);
    gl_.BindRenderbuffer(kRENDERBUFFER, v.color);
    gl_.EGLImageTargetRenderbufferStorageOES(kRENDERBUFFER, w.store.color_image);
    v.has_front = w.store.front_image != EGL_NO_IMAGE_KHR;
    if (v.has_front) {
      gl_.BindRenderbuffer(kRENDERBUFFER, v.front);
      gl_.EGLImageTargetRenderbufferStorageOES(kRENDERBUFFER, w.store.front_image);
    }
    const bool has_ds = w.store.depth_image != EGL_NO_IMAGE_KHR;
    if (has_ds) {
      gl_.BindTexture(kTEXTURE_2D, v.depth);
      gl_.EGLImageTargetTexture2DOES(kTEXTURE_2D, w.store.depth_image);
    }
    bool complete;
    if (v.samples) {
      const ViewImages images{v.color, v.has_front ? v.front : 0, has_ds ? v.depth : 0};
      complete = attach(gl_, v.ms, images, v.fbo, v.samples, w.width, w.height, v.has_depth,
                        v.has_stencil);
    } else {
      gl_.BindFramebuffer(kDRAW_FRAMEBUFFER, v.fbo);
      gl_.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kCOLOR_ATTACHMENT0, kRENDERBUFFER, v.color);
      if (v.has_front)
        gl_.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kCOLOR_ATTACHMENT1, kRENDERBUFFER, v.front);
      if (has_ds && v.has_depth)
        gl_.FramebufferTexture2D(kDRAW_FRAMEBUFFER, kDEPTH_ATTACHMENT, kTEXTURE_2D, v.depth, 0);
      if (has_ds && v.has_stencil)
        gl_.FramebufferTexture2D(kDRAW_FRAMEBUFFER, kSTENCIL_ATTACHMENT, kTEXTURE_2D, v.depth, 0);
      complete = gl_.CheckFramebufferStatus(kDRAW_FRAMEBUFFER) == kFRAMEBUFFER_COMPLETE;
    }
    gl_.BindRenderbuffer(kRENDERBUFFER, static_cast<GLuint>(rb));
    gl_.BindTexture(kTEXTURE_2D, static_cast<GLuint>(tex));
    gl_.BindFramebuffer(kDRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
    if (!complete) return nullptr;
    v.generation = w.generation;
    return &v;
  }

  void delete_view(View& v) {
    gl_.DeleteFramebuffers(1, &v.fbo);
    gl_.DeleteRenderbuffers(1, &v.color);
    gl_.DeleteRenderbuffers(1, &v.front);
    gl_.DeleteTextures(1, &v.depth);
    if (!v.samples) return;
    for (GLuint rb : {v.ms.color, v.ms.front, v.ms.depth})
      if (rb) gl_.DeleteRenderbuffers(1, &rb);
    gl_.DeleteFramebuffers(1, &v.ms.samples_fbo);
    gl_.DeleteFramebuffers(1, &v.ms.images_fbo);
  }
  // What the current context `c` drew into its draw window goes to the window's images.
  void resolve_drawn(EglContext& c) {
    auto it = c.views.find(c.draw_serial);
    if (it != c.views.end() && it->second.samples && live_.count(c.draw_serial))
      resolve_samples(gl_, it->second.ms);
  }
  // Views of destroyed windows, deleted while their context is current.
  void forget_dead_views(EglContext& c) {
    for (auto it = c.views.begin(); it != c.views.end();) {
      if (live_.count(it->first)) {
        ++it;
        continue;
      }
      delete_view(it->second);
      it = c.views.erase(it);
    }
  }

  GLuint next_name() {
    GLuint n = next_private_--;
    if (next_private_ == kPrivateBottom) next_private_ = kPrivateTop;  // a billion names later
    return n;
  }

  EglContext* current() {
    EGLContext c = eglGetCurrentContext();
    return ours(c);
  }
  static ContextViews* current_views(void* self) {
    return static_cast<EglBackend*>(self)->current();
  }

  std::string description_;
  MesaNames names_;
  OwnGL gl_{};
  Framebuffer0 fb0_{gl_, &current_views, this};
  EGLDisplay dpy_ = EGL_NO_DISPLAY;
  EGLContext root_ = EGL_NO_CONTEXT;
  PFNEGLCREATEIMAGEKHRPROC create_image_ = nullptr;
  PFNEGLDESTROYIMAGEKHRPROC destroy_image_ = nullptr;
  std::uint64_t last_serial_ = 0;
  std::unordered_set<std::uint64_t> live_;  // serials of windows that exist
  GLuint next_private_ = kPrivateTop;
  GLint max_samples_ = 0;  // GL_MAX_SAMPLES
  std::mutex map_mu_;      // by_egl_ is read by the translations, outside the SPU's lock
  std::unordered_map<EGLContext, EglContext*> by_egl_;
};

EglWindow::~EglWindow() {
  backend.destroy_window(*this);
}

EglContext::~EglContext() {
  backend.destroy_context(*this);
}

void EglBackend::install(DispatchTable& t) {
  fb0_.install(t);
}

}  // namespace

std::unique_ptr<Backend> make_egl_backend(std::string* error) {
  auto b = std::make_unique<EglBackend>();
  if (!b->init(error)) return nullptr;
  return b;
}

}  // namespace tessera::render
