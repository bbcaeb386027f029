// The glx backend: one real X window per server window, drawn by the system libGL's GLX (on
// a wall, the display of the machine driving a projector; under Xvfb, Mesa llvmpipe).
//
// - The system libGL.so.1 is opened by full path (RealGL: CR_SYSTEM_GL_PATH, else the one
//   found at build time) and refused if it is Tessera's faker, which crserver must never
//   load. GL commands go to its functions, which dispatch to the context current on the
//   calling thread.
// - A window is an X window with the FBConfig closest to the client's visual bits. A
//   double-buffered window has real front and back buffers, so GL_FRONT and GL_BACK need no
//   help here (the other backends emulate them).
// - Frames are read from the back buffer just before glXSwapBuffers, not from the front
//   after it: the front buffer is the X window, whose pixels the X server keeps only where
//   the window is mapped, on screen and not covered (pixel ownership), while the back buffer
//   is the client's own memory and holds exactly what was drawn. The read uses a private
//   context of the backend made current on the window for that moment, so none of the
//   program's pixel-store, pixel-transfer or framebuffer state can change the picture.
// - Xlib's default error handler ends the process. A failed GLX call (a context version the
//   driver lacks, a bad match) must only fail that call, so the backend installs a handler
//   that logs X errors instead; it is the process's, installed once and never taken back,
//   because a handler restored by one thread while another still needs it would bring the
//   default back at random.

#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <cstring>
#include <map>
#include <mutex>
#include <vector>

#include "backend.h"
#include "render_spu.h"
#include "tessera/dispatch/real_gl.h"
#include "tessera/log.h"

namespace tessera::render {
namespace {

// GLX and GL tokens (this file includes neither glx.h nor gl.h: the generated types are the
// ones, and glx.h's would clash with them).
constexpr int GLX_RGBA_TYPE = 0x8014, GLX_X_RENDERABLE = 0x8012, GLX_DRAWABLE_TYPE = 0x8010,
              GLX_WINDOW_BIT = 1, GLX_RENDER_TYPE = 0x8011, GLX_RGBA_BIT = 1,
              GLX_X_VISUAL_TYPE = 0x22, GLX_TRUE_COLOR = 0x8002, GLX_RED_SIZE = 8,
              GLX_GREEN_SIZE = 9, GLX_BLUE_SIZE = 10, GLX_ALPHA_SIZE = 11, GLX_DEPTH_SIZE = 12,
              GLX_STENCIL_SIZE = 13, GLX_ACCUM_RED_SIZE = 14, GLX_ACCUM_GREEN_SIZE = 15,
              GLX_ACCUM_BLUE_SIZE = 16, GLX_DOUBLEBUFFER = 5, GLX_SAMPLE_BUFFERS = 100000,
              GLX_SAMPLES = 100001;
constexpr GLenum GL_FRONT = 0x0404, GL_BACK = 0x0405, GL_RGBA = 0x1908, GL_UNSIGNED_BYTE = 0x1401;
constexpr int kCONTEXT_MAJOR_VERSION = 0x2091, kCONTEXT_MINOR_VERSION = 0x2092,
              kCONTEXT_PROFILE_MASK = 0x9126, kCONTEXT_COMPATIBILITY_PROFILE_BIT = 2;

int log_x_error(Display* dpy, XErrorEvent* e) {
  char text[256] = "";
  XGetErrorText(dpy, e->error_code, text, sizeof text);
  log_error("render: glx backend: X error " + std::to_string(e->error_code) + " (" + text +
            ") in request " + std::to_string(e->request_code) + "." +
            std::to_string(e->minor_code) + "; the call that caused it fails");
  return 0;
}

// The GLX functions the backend calls, from the system libGL.
struct Glx {
  GLXFBConfig* (*ChooseFBConfig)(Display*, int, const int*, int*) = nullptr;
  XVisualInfo* (*GetVisualFromFBConfig)(Display*, GLXFBConfig) = nullptr;
  GLXContext (*CreateNewContext)(Display*, GLXFBConfig, int, GLXContext, Bool) = nullptr;
  GLXContext (*CreateContextAttribsARB)(Display*, GLXFBConfig, GLXContext, Bool,
                                        const int*) = nullptr;
  void (*DestroyContext)(Display*, GLXContext) = nullptr;
  Bool (*MakeContextCurrent)(Display*, GLXDrawable, GLXDrawable, GLXContext) = nullptr;
  GLXContext (*GetCurrentContext)() = nullptr;
  GLXDrawable (*GetCurrentDrawable)() = nullptr;
  GLXDrawable (*GetCurrentReadDrawable)() = nullptr;
  Display* (*GetCurrentDisplay)() = nullptr;
  void (*SwapBuffers)(Display*, GLXDrawable) = nullptr;
  Bool (*QueryVersion)(Display*, int*, int*) = nullptr;
  int (*GetFBConfigAttrib)(Display*, GLXFBConfig, int, int*) = nullptr;
};

// The GL functions the backend calls itself.
struct OwnGL {
  void (*Finish)() = nullptr;
  void (*ReadBuffer)(GLenum) = nullptr;
  void (*ReadPixels)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*) = nullptr;
};

class GlxWindow : public BackendWindow {
 public:
  ~GlxWindow() override {
    if (dpy && xid) {
      XDestroyWindow(dpy, xid);
      XFlush(dpy);
    }
    if (colormap) XFreeColormap(dpy, colormap);
  }
  Display* dpy = nullptr;
  Window xid = 0;
  Colormap colormap = 0;
  GLXFBConfig config = nullptr;
  bool bound = false;  // a context has been bound to it (the driver knows it)
};

class GlxContext : public BackendContext {
 public:
  GlxContext(Display* d, GLXContext c, void (*destroy)(Display*, GLXContext))
      : dpy(d), ctx(c), destroy_(destroy) {}
  ~GlxContext() override { destroy_(dpy, ctx); }
  Display* dpy;
  GLXContext ctx;

 private:
  void (*destroy_)(Display*, GLXContext);
};

// An int, not a bool: init() ands them bitwise so that every one is loaded, and clang warns of
// bitwise operators on bools.
template <class F>
int load(RealGL& gl, F*& fn, const char* name) {
  fn = reinterpret_cast<F*>(gl.proc(name));
  return fn != nullptr ? 1 : 0;
}

class GlxBackend : public Backend {
 public:
  ~GlxBackend() override {
    // The SPU has destroyed every context and window by now.
    for (auto& [config, ctx] : readers_) glx_.DestroyContext(dpy_, ctx);
    if (dpy_) XCloseDisplay(dpy_);
  }

  bool init(const std::string& display, std::string* error) {
    XInitThreads();  // several client threads of one SPU instance share the connection
    static std::once_flag handler_once;
    std::call_once(handler_once, [] { XSetErrorHandler(&log_x_error); });
    std::string why;
    gl_ = RealGL::open(&why);
    if (!gl_) return fail(error, why);
    RealGL& g = *gl_;
    bool all = 0 != (load(g, glx_.ChooseFBConfig, "glXChooseFBConfig") &
                     load(g, glx_.GetVisualFromFBConfig, "glXGetVisualFromFBConfig") &
                     load(g, glx_.CreateNewContext, "glXCreateNewContext") &
                     load(g, glx_.DestroyContext, "glXDestroyContext") &
                     load(g, glx_.MakeContextCurrent, "glXMakeContextCurrent") &
                     load(g, glx_.GetCurrentContext, "glXGetCurrentContext") &
                     load(g, glx_.GetCurrentDrawable, "glXGetCurrentDrawable") &
                     load(g, glx_.GetCurrentReadDrawable, "glXGetCurrentReadDrawable") &
                     load(g, glx_.GetCurrentDisplay, "glXGetCurrentDisplay") &
                     load(g, glx_.SwapBuffers, "glXSwapBuffers") &
                     load(g, glx_.QueryVersion, "glXQueryVersion") &
                     load(g, glx_.GetFBConfigAttrib, "glXGetFBConfigAttrib") &
                     load(g, own_.Finish, "glFinish") & load(g, own_.ReadBuffer, "glReadBuffer") &
                     load(g, own_.ReadPixels, "glReadPixels"));
    if (!all)
      return fail(error, "the system libGL '" + g.path() + "' lacks a GLX 1.3 or GL 1.0 function");
    load(g, glx_.CreateContextAttribsARB, "glXCreateContextAttribsARB");
    const char* name = display.empty() ? std::getenv("DISPLAY") : display.c_str();
    std::string shown = name && *name ? "'" + std::string(name) + "'" : "(none: DISPLAY is unset)";
    if (!name || !*name)
      return fail(error, "no X display: render.display is empty and DISPLAY is unset");
    dpy_ = XOpenDisplay(name);
    if (!dpy_) return fail(error, "cannot open the X display " + shown);
    int major = 0, minor = 0;
    if (!glx_.QueryVersion(dpy_, &major, &minor) || major < 1 || (major == 1 && minor < 3))
      return fail(error, "the X display " + shown + " has no GLX 1.3 (it says " +
                             std::to_string(major) + "." + std::to_string(minor) + ")");
    description_ = "the glx backend (GLX " + std::to_string(major) + "." + std::to_string(minor) +
                   " on X display " + shown + ")";
    return true;
  }

  const std::string& description() const override { return description_; }

  void* gl_proc(const char* name) override {
    // glXGetProcAddress makes up an entry point for any name; Mesa's own table says which
    // ones do something.
    if (!names_.knows(name)) return nullptr;
    return gl_->proc(name);
  }

  std::unique_ptr<BackendContext> create_context(const ContextRequest& req, BackendContext* share,
                                                 std::string* error) override {
    if (req.es()) {
      *error = "the glx backend makes no OpenGL ES contexts (the egl backend does)";
      return nullptr;
    }
    GLXFBConfig config = choose(req.visual, error);
    if (!config) return nullptr;
    GLXContext shared = share ? static_cast<GlxContext*>(share)->ctx : nullptr;
    int major = req.major >= 1 ? req.major : 1,
        minor = req.major >= 1 && req.minor >= 0 ? req.minor : 0;
    if (req.core()) major = req.core_major(), minor = req.core_minor();
    GLXContext c = nullptr;
    // The compatibility profile unless the program asked for core (ContextRequest::core);
    // Mesa gives the highest version it has for any version asked not above it.
    if (glx_.CreateContextAttribsARB) {
      auto attribs = [&](int ma, int mi) {
        bool core = req.core() && (ma != 1 || mi != 0);
        return std::vector<int>{kCONTEXT_MAJOR_VERSION,
                                ma,
                                kCONTEXT_MINOR_VERSION,
                                mi,
                                kCONTEXT_PROFILE_MASK,
                                core ? 1 : kCONTEXT_COMPATIBILITY_PROFILE_BIT,
                                0x2094,  // GLX_CONTEXT_FLAGS_ARB
                                ma != 1 || mi != 0 ? req.flags() : 0,
                                0};
      };
      c = glx_.CreateContextAttribsARB(dpy_, config, shared, True, attribs(major, minor).data());
      XSync(dpy_, False);
      if (!c && (major != 1 || minor != 0)) {
        log_warn("render: GLX has no GL " + std::to_string(major) + "." + std::to_string(minor) +
                 " compatibility context; using the highest version it has");
        c = glx_.CreateContextAttribsARB(dpy_, config, shared, True, attribs(1, 0).data());
        XSync(dpy_, False);
      }
    }
    if (!c) {
      c = glx_.CreateNewContext(dpy_, config, GLX_RGBA_TYPE, shared, True);
      XSync(dpy_, False);
    }
    if (!c) return fail_null<BackendContext>(error, "glXCreateNewContext failed");
    return std::make_unique<GlxContext>(dpy_, c, glx_.DestroyContext);
  }

  std::unique_ptr<BackendWindow> create_window(unsigned visual, int width, int height,
                                               std::string* error) override {
    GLXFBConfig config = choose(visual, error);
    if (!config) return nullptr;
    XVisualInfo* vi = glx_.GetVisualFromFBConfig(dpy_, config);
    if (!vi) return fail_null<BackendWindow>(error, "the chosen FBConfig has no X visual");
    auto w = std::make_unique<GlxWindow>();
    w->dpy = dpy_;
    w->config = config;
    Window root = RootWindow(dpy_, vi->screen);
    w->colormap = XCreateColormap(dpy_, root, vi->visual, AllocNone);
    XSetWindowAttributes attrs{};
    attrs.colormap = w->colormap;
    attrs.border_pixel = 0;
    attrs.background_pixel = 0;
    attrs.event_mask = 0;
    w->xid = XCreateWindow(dpy_, root, 0, 0, static_cast<unsigned>(width),
                           static_cast<unsigned>(height), 0, vi->depth, InputOutput, vi->visual,
                           CWColormap | CWBorderPixel | CWBackPixel | CWEventMask, &attrs);
    XFree(vi);
    if (!w->xid) return fail_null<BackendWindow>(error, "XCreateWindow failed");
    XMapWindow(dpy_, w->xid);
    XSync(dpy_, False);
    w->width = width;
    w->height = height;
    w->visual = visual;
    return w;
  }

  void set_title(BackendWindow& window, const std::string& title) override {
    auto& w = static_cast<GlxWindow&>(window);
    XStoreName(dpy_, w.xid, title.c_str());
    XFlush(dpy_);
  }

  bool resize_window(BackendWindow& window, int width, int height, std::string* error) override {
    (void)error;
    auto& w = static_cast<GlxWindow&>(window);
    XResizeWindow(dpy_, w.xid, static_cast<unsigned>(width), static_cast<unsigned>(height));
    // The driver asks the server for the drawable's size; it must have the new one by then.
    XSync(dpy_, False);
    w.width = width;
    w.height = height;
    // Mesa's drisw asks for a drawable's size again only after a swap has invalidated it;
    // binding again does not. The swap shows the old frame once more, and the buffers'
    // contents are undefined after a resize anyway.
    if (w.bound) glx_.SwapBuffers(dpy_, w.xid);
    return true;
  }

  bool make_current(BackendContext& context, BackendWindow& draw_window, BackendWindow& read_window,
                    bool first, std::string* error) override {
    (void)first;  // GLX itself gives a fresh context the window's viewport and GL_BACK
    auto& c = static_cast<GlxContext&>(context);
    auto& draw = static_cast<GlxWindow&>(draw_window);
    auto& read = static_cast<GlxWindow&>(read_window);
    if (!glx_.MakeContextCurrent(dpy_, draw.xid, read.xid, c.ctx)) {
      XSync(dpy_, False);
      return fail(error, "glXMakeContextCurrent failed");
    }
    draw.bound = read.bound = true;
    return true;
  }

  void release(BackendContext& current) override {
    if (glx_.GetCurrentContext() == static_cast<GlxContext&>(current).ctx)
      glx_.MakeContextCurrent(dpy_, None, None, nullptr);
  }

  bool swap(BackendContext* current, BackendWindow& window, png::Image* out,
            std::string* error) override {
    auto& w = static_cast<GlxWindow&>(window);
    GLXContext mine = glx_.GetCurrentContext();
    if (current) {
      if (mine != static_cast<GlxContext*>(current)->ctx)
        return fail(error,
                    "its context is no longer current on this thread (another render SPU bound "
                    "one)");
      // llvmpipe renders each context on threads of its own; the read below is another
      // context's and must see everything drawn.
      own_.Finish();
    }
    GLXContext reader = reader_for(w.config, error);
    if (!reader) return false;
    Display* prev_dpy = glx_.GetCurrentDisplay();
    GLXDrawable prev_draw = glx_.GetCurrentDrawable(), prev_read = glx_.GetCurrentReadDrawable();
    if (!glx_.MakeContextCurrent(dpy_, w.xid, w.xid, reader)) {
      XSync(dpy_, False);
      return fail(error, "cannot bind the backend's reading context to the window");
    }
    std::vector<unsigned char> rows;
    bool ok = true;
    try {
      rows.resize(std::size_t(w.width) * std::size_t(w.height) * 4);
      *out = png::Image(static_cast<uint32_t>(w.width), static_cast<uint32_t>(w.height));
    } catch (const std::bad_alloc&) {
      ok = fail(error, "no memory for a copy of the frame");
    }
    if (ok) {
      own_.ReadBuffer(w.visual & kVisualDouble ? GL_BACK : GL_FRONT);
      own_.ReadPixels(0, 0, w.width, w.height, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
    }
    glx_.SwapBuffers(dpy_, w.xid);
    if (mine)
      glx_.MakeContextCurrent(prev_dpy ? prev_dpy : dpy_, prev_draw, prev_read, mine);
    else
      glx_.MakeContextCurrent(dpy_, None, None, nullptr);
    XFlush(dpy_);
    if (!ok) return false;
    const std::size_t stride = std::size_t(w.width) * 4;
    for (int y = 0; y < w.height; ++y)
      std::memcpy(out->pixel(0, static_cast<uint32_t>(w.height - 1 - y)), &rows[y * stride],
                  stride);
    return true;
  }

 private:
  static bool fail(std::string* error, std::string message) {
    *error = std::move(message);
    return false;
  }
  template <class T>
  static std::unique_ptr<T> fail_null(std::string* error, std::string message) {
    *error = std::move(message);
    return nullptr;
  }

  // The FBConfig for crCreateContext/crWindowCreate visual bits: RGB8, and alpha, depth,
  // stencil, accumulation and multisample only as asked (the sizes the other backends give).
  GLXFBConfig choose(unsigned visual, std::string* error) {
    auto it = configs_.find(visual);
    if (it != configs_.end()) return it->second;
    const int attribs[] = {GLX_X_RENDERABLE,
                           True,
                           GLX_DRAWABLE_TYPE,
                           GLX_WINDOW_BIT,
                           GLX_RENDER_TYPE,
                           GLX_RGBA_BIT,
                           GLX_X_VISUAL_TYPE,
                           GLX_TRUE_COLOR,
                           GLX_RED_SIZE,
                           8,
                           GLX_GREEN_SIZE,
                           8,
                           GLX_BLUE_SIZE,
                           8,
                           GLX_ALPHA_SIZE,
                           visual & kVisualAlpha ? 8 : 0,
                           GLX_DEPTH_SIZE,
                           visual & kVisualDepth ? 24 : 0,
                           GLX_STENCIL_SIZE,
                           visual & kVisualStencil ? 8 : 0,
                           GLX_ACCUM_RED_SIZE,
                           visual & kVisualAccum ? 16 : 0,
                           GLX_ACCUM_GREEN_SIZE,
                           visual & kVisualAccum ? 16 : 0,
                           GLX_ACCUM_BLUE_SIZE,
                           visual & kVisualAccum ? 16 : 0,
                           GLX_DOUBLEBUFFER,
                           visual & kVisualDouble ? True : False,
                           GLX_SAMPLE_BUFFERS,
                           visual & kVisualMultisample ? 1 : 0,
                           GLX_SAMPLES,
                           visual_samples(visual),
                           None};
    int n = 0;
    GLXFBConfig* list = glx_.ChooseFBConfig(dpy_, DefaultScreen(dpy_), attribs, &n);
    if (!list || n < 1) {
      if (list) XFree(list);
      char bits[16];
      std::snprintf(bits, sizeof bits, "0x%x", visual);
      *error = std::string("the X display has no FBConfig for visual bits ") + bits +
               " (double 1, depth 2, stencil 4, alpha 8, accum 16, multisample 32, samples << 8)";
      return nullptr;
    }
    // GLX sorts the deepest buffers first; the same sizes as the other backends give are
    // preferred, so a program sees the same GL_DEPTH_BITS whichever backend draws it.
    auto size = [&](GLXFBConfig cfg, int attrib) {
      int v = 0;
      glx_.GetFBConfigAttrib(dpy_, cfg, attrib, &v);
      return v;
    };
    GLXFBConfig c = list[0];
    for (int i = 0; i < n; ++i) {
      if (size(list[i], GLX_DEPTH_SIZE) == (visual & kVisualDepth ? 24 : 0) &&
          size(list[i], GLX_STENCIL_SIZE) == (visual & kVisualStencil ? 8 : 0) &&
          size(list[i], GLX_ALPHA_SIZE) == (visual & kVisualAlpha ? 8 : 0)) {
        c = list[i];
        break;
      }
    }
    XFree(list);
    configs_[visual] = c;
    return c;
  }

  GLXContext reader_for(GLXFBConfig config, std::string* error) {
    auto it = readers_.find(config);
    if (it != readers_.end()) return it->second;
    GLXContext c = glx_.CreateNewContext(dpy_, config, GLX_RGBA_TYPE, nullptr, True);
    XSync(dpy_, False);
    if (!c) return fail(error, "cannot make the backend's reading context"), nullptr;
    readers_[config] = c;
    return c;
  }

  std::unique_ptr<RealGL> gl_;
  Glx glx_;
  OwnGL own_;
  MesaNames names_;
  Display* dpy_ = nullptr;
  std::string description_;
  std::map<unsigned, GLXFBConfig> configs_;    // by visual bits
  std::map<GLXFBConfig, GLXContext> readers_;  // one reading context per FBConfig
};

}  // namespace

std::unique_ptr<Backend> make_glx_backend(const std::string& display, std::string* error) {
  auto b = std::make_unique<GlxBackend>();
  if (!b->init(display, error)) return nullptr;
  return b;
}

}  // namespace tessera::render
