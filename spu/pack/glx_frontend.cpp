#include "glx_frontend.h"

#include <algorithm>
#include <cstdlib>

#include "local_glx.h"
#include "tessera/spu/x_errors_aside.h"

namespace tessera::pack {
namespace {
// GLX tokens (glx.h) answered here; the FBConfig ones are in fb_configs.cpp.
constexpr int kGLX_WIDTH = 0x801D, kGLX_HEIGHT = 0x801E, kGLX_FBCONFIG_ID = 0x8013,
              kGLX_PRESERVED_CONTENTS = 0x801B, kGLX_LARGEST_PBUFFER = 0x801C,
              kGLX_PBUFFER_HEIGHT = 0x8040, kGLX_PBUFFER_WIDTH = 0x8041;
constexpr unsigned char kX_GLXGetDrawableAttributes = 29, kX_GLXCreatePbuffer = 27,
                        kX_GLXDestroyPbuffer = 28;
constexpr int kGLX_SWAP_INTERVAL = 0x20F1, kGLX_MAX_SWAP_INTERVAL = 0x20F2,
              kGLX_LATE_SWAPS_TEAR = 0x20F3, kGLX_BACK_BUFFER_AGE = 0x20F4, kGLX_EXTENSIONS = 3;
constexpr int kMaxSwapInterval = 1000;
constexpr unsigned char kX_GLXDestroyWindow = 32;
constexpr int kGLXBadWindow = 12;
constexpr int kGLXBadDrawable = 2, kGLXBadFBConfig = 9, kGLXBadPbuffer = 10;
constexpr int kGLX_CONTEXT_MAJOR = 0x2091, kGLX_CONTEXT_MINOR = 0x2092,
              kGLX_CONTEXT_PROFILE_MASK = 0x9126, kGLX_CONTEXT_FLAGS = 0x2094,
              kGLX_RENDER_TYPE = 0x8011, kGLX_RGBA_TYPE = 0x8014, kGLX_COLOR_INDEX_TYPE = 0x8015,
              kGLX_CONTEXT_DEBUG_BIT = 0x1, kGLX_CONTEXT_FORWARD_COMPATIBLE_BIT = 0x2,
              kCORE_BIT = 0x1, kCOMPATIBILITY_BIT = 0x2;
// GLX_ARB_context_flush_control.
constexpr int kGLX_CONTEXT_RELEASE_BEHAVIOR = 0x2097, kGLX_RELEASE_BEHAVIOR_NONE = 0,
              kGLX_RELEASE_BEHAVIOR_FLUSH = 0x2098;
constexpr unsigned char kX_GLXCreateContextAttribsARB = 34, kX_GLXCreateNewContext = 24;
constexpr int kGLXBadProfileARB = 13;
}  // namespace

const char* GlxFrontend::glx_extensions() {
  std::call_once(extensions_once_, [&] {
    // What the frontend adds to the answers of spu/glx: multisample configs, pbuffers (also
    // as SGIX's), a back buffer's age (always 0, "unknown": a server's back buffer is not
    // the program's to keep) and negative swap intervals (kept and answered; a server does
    // not wait for a vertical blank either way), the servers' renderer, and contexts whose
    // release does not flush (make_current). Left out on purpose: docs/architecture.md,
    // "GLX extensions".
    extensions_ = std::string(glx::kExtensions) +
                  " GLX_ARB_context_flush_control GLX_ARB_multisample GLX_EXT_buffer_age"
                  " GLX_EXT_swap_control_tear GLX_MESA_query_renderer GLX_SGIX_pbuffer";
    // GLX_EXT_create_context_es_profile names the ES 3.x versions too (es2_profile only 2.0).
    if (makes_es())
      extensions_ += " GLX_EXT_create_context_es2_profile GLX_EXT_create_context_es_profile";
  });
  return extensions_.c_str();
}

void GlxFrontend::drawable_size(Display* d, GLXDrawable w, int* width, int* height) {
  {
    std::lock_guard lock(drawables_->mu);
    auto it = drawables_->pbuffers.find(w);
    if (it != drawables_->pbuffers.end()) {
      *width = it->second.width;
      *height = it->second.height;
      return;
    }
    auto px = drawables_->pixmaps.find(w);
    if (px != drawables_->pixmaps.end()) {
      *width = px->second.width;
      *height = px->second.height;
      return;
    }
  }
  int x, y;
  unsigned wd = 0, ht = 0, border, depth;
  ::Window root;
  if (d && w) XGetGeometry(d, w, &root, &x, &y, &wd, &ht, &border, &depth);
  *width = static_cast<int>(wd);
  *height = static_cast<int>(ht);
}

GLXPbuffer GlxFrontend::create_pbuffer(Display* d, GLXFBConfig config, int width, int height,
                                       const int* a) {
  const FbConfig* f = configs_.find(config);
  if (!f) {
    glx::raise_error(d, kX_GLXCreatePbuffer, kGLXBadFBConfig, 0);
    return 0;
  }
  GlxDrawables::Pbuffer p;
  p.width = width;
  p.height = height;
  p.config = f->id;
  for (; a && a[0]; a += 2) {
    if (a[0] == kGLX_PBUFFER_WIDTH) p.width = a[1];
    if (a[0] == kGLX_PBUFFER_HEIGHT) p.height = a[1];
    if (a[0] == kGLX_PRESERVED_CONTENTS) p.preserved = a[1] != 0;
    if (a[0] == kGLX_LARGEST_PBUFFER) p.largest = a[1] != 0;
  }
  if (p.largest) {
    p.width = std::min(p.width, kMaxPbufferSide);
    p.height = std::min(p.height, kMaxPbufferSide);
  }
  if (p.width < 0 || p.height < 0 || p.width > kMaxPbufferSide || p.height > kMaxPbufferSide) {
    glx::raise_error(d, kX_GLXCreatePbuffer, -BadAlloc, 0);
    return 0;
  }
  // An id from the display's own range, as the X server's GLX would give out: it cannot
  // be any window's or pixmap's of this client.
  GLXPbuffer id = d ? XAllocID(d) : 0;
  if (!id) return 0;
  std::lock_guard lock(drawables_->mu);
  drawables_->pbuffers[id] = p;
  return id;
}

void GlxFrontend::destroy_offscreen(Display* d, GLXDrawable id, bool pixmap, unsigned char minor,
                                    int glx_error) {
  {
    std::lock_guard lock(drawables_->mu);
    const bool erased = pixmap ? drawables_->pixmaps.erase(id) : drawables_->pbuffers.erase(id);
    if (!erased) {
      glx::raise_error(d, minor, glx_error, id);
      return;
    }
  }
  drawable_destroyed(id);
}

void GlxFrontend::destroy_pbuffer(Display* d, GLXPbuffer p) {
  destroy_offscreen(d, p, false, kX_GLXDestroyPbuffer, kGLXBadPbuffer);
}

bool GlxFrontend::size_attrib(int attr, int width, int height, int config, unsigned int* v) {
  switch (attr) {
    case kGLX_WIDTH:
      *v = unsigned(width);
      return true;
    case kGLX_HEIGHT:
      *v = unsigned(height);
      return true;
    case kGLX_FBCONFIG_ID:
      *v = unsigned(config);
      return true;
  }
  return false;
}

bool GlxFrontend::pbuffer_attrib(GLXDrawable d, int attr, unsigned int* v) {
  std::lock_guard lock(drawables_->mu);
  auto it = drawables_->pbuffers.find(d);
  if (it == drawables_->pbuffers.end()) return false;
  const GlxDrawables::Pbuffer& p = it->second;
  if (size_attrib(attr, p.width, p.height, p.config, v)) return true;
  switch (attr) {
    case kGLX_PRESERVED_CONTENTS:
      *v = p.preserved;
      break;
    case kGLX_LARGEST_PBUFFER:
      *v = p.largest;
      break;
    default:
      *v = 0;
  }
  return true;
}

GLXContext GlxFrontend::create_context_attribs(Display* d, GLXFBConfig c, GLXContext share,
                                               const int* a) {
  // GLX_ARB_create_context(_profile) and GLX_EXT_create_context_es(2)_profile: what they
  // define is checked here, with the X error each names, before the servers are asked.
  auto refuse = [d](int error) -> GLXContext {
    glx::raise_error(d, kX_GLXCreateContextAttribsARB, error, 0);
    return nullptr;
  };
  const FbConfig* config = configs_.find(c);
  if (!config) return refuse(kGLXBadFBConfig);
  int major = 1, minor = 0, profile = -1, flags = 0, render_type = kGLX_RGBA_TYPE;
  bool profile_given = false;  // any value, negative ones (bit 31) included
  bool release_flushes = true;
  for (; a && a[0]; a += 2) {
    switch (a[0]) {
      case kGLX_CONTEXT_MAJOR:
        major = a[1];
        break;
      case kGLX_CONTEXT_MINOR:
        minor = a[1];
        break;
      case kGLX_CONTEXT_PROFILE_MASK:
        profile = a[1];
        profile_given = true;
        break;
      case kGLX_CONTEXT_FLAGS:
        flags = a[1];
        break;
      case kGLX_RENDER_TYPE:
        render_type = a[1];
        break;
      case kGLX_CONTEXT_RELEASE_BEHAVIOR:
        if (a[1] != kGLX_RELEASE_BEHAVIOR_NONE && a[1] != kGLX_RELEASE_BEHAVIOR_FLUSH)
          return refuse(-BadValue);
        release_flushes = a[1] == kGLX_RELEASE_BEHAVIOR_FLUSH;
        break;
      default:  // robustness, no_error: not offered (docs/architecture.md)
        return refuse(-BadValue);
    }
  }
  if (render_type != kGLX_RGBA_TYPE && render_type != kGLX_COLOR_INDEX_TYPE)
    return refuse(-BadValue);
  if (flags & ~(kGLX_CONTEXT_DEBUG_BIT | kGLX_CONTEXT_FORWARD_COMPATIBLE_BIT))
    return refuse(-BadValue);
  const bool es_offered = makes_es();
  if (profile_given && profile != kCORE_BIT && profile != kCOMPATIBILITY_BIT &&
      !(profile == kES_BIT && es_offered))
    return refuse(kGLXBadProfileARB);
  if (profile == kES_BIT) {
    // ES 2.0 and 3.0-3.2; any other version is a profile the implementation lacks.
    if (!((major == 2 && minor == 0) || (major == 3 && minor >= 0 && minor <= 2)))
      return refuse(kGLXBadProfileARB);
  } else {
    static constexpr int kLastMinor[] = {-1, 5, 1, 3, 6};  // GL 1.0-1.5, 2.0-2.1, 3.0-3.3, 4.0-4.6
    if (major < 1 || major > 4 || minor < 0 || minor > kLastMinor[major]) return refuse(-BadMatch);
    if ((flags & kGLX_CONTEXT_FORWARD_COMPATIBLE_BIT) && major < 3) return refuse(-BadMatch);
  }
  // No config here has color index; GL 3.0 and later have none at all.
  if (render_type == kGLX_COLOR_INDEX_TYPE) return refuse(-BadMatch);
  // GLX_ARB_create_context_profile: the default profile is core (for 3.2 and later, where
  // profiles exist). A forward-compatible GL 3.1 has no ARB_compatibility: the core of its
  // day, and what a core profile of 3.2 or later gives it on the server.
  if (!profile_given) profile = major > 3 || (major == 3 && minor >= 2) ? kCORE_BIT : 0;
  if (profile == kCOMPATIBILITY_BIT) profile = 0;
  if (!es_profile(profile) && (flags & kGLX_CONTEXT_FORWARD_COMPATIBLE_BIT) && major == 3 &&
      minor == 1)
    profile = kCORE_BIT;
  // The flags travel in the profile's high 16 bits (overlay.toml, crCreateContext), with
  // kWireReleaseNone beside GLX's.
  if (!release_flushes) flags |= kWireReleaseNone;
  const int wire = (profile & 0xFFFF) | int(unsigned(flags & 0xFFFF) << 16);
  GLXContext ctx = create_context(*config, share, major, minor, wire);
  // A version and profile the servers cannot make: GLX's BadMatch.
  if (!ctx) return refuse(-BadMatch);
  return ctx;
}

bool GlxFrontend::window_exists(Display* d, Window w) {
  if (!d || !w) return false;
  // Asked with the program's error handler set aside: a window that is gone is X's BadWindow,
  // which is not the program's to see (GLXBadWindow is what it gets).
  XSync(d, False);
  XWindowAttributes a;
  return with_x_errors_aside([&] { return XGetWindowAttributes(d, w, &a) != 0; });
}

int GlxFrontend::visual_id(Display* d) {
  XVisualInfo* vi = glx::default_visual(d, d ? DefaultScreen(d) : 0);
  int id = vi ? static_cast<int>(vi->visualid) : 0;
  if (vi) XFree(vi);
  return id;
}

void GlxFrontend::make_current(Display* d, GLXDrawable w, GLXDrawable r, GLXContext c) {
  // A GLX pixmap the context lets go of gets its picture first, from the old binding.
  if (cur_ctx_ && (w != cur_draw_ || c != cur_ctx_)) pixmap_done(cur_draw_);
  make_current_on_wire(d, w, r, c);
  // GLX_ARB_context_flush_control: a context let go of flushes, unless it was made with
  // GLX_CONTEXT_RELEASE_BEHAVIOR_NONE_ARB; then what it queued stays queued.
  if (cur_ctx_ && c != cur_ctx_) released(cur_ctx_);
  cur_dpy_ = d;
  cur_draw_ = c ? w : 0;
  cur_read_ = c ? r : 0;
  cur_ctx_ = c;
}

void GlxFrontend::install_glx(DispatchTable& t) {
  glx::install_identity(t);
  t.glXQueryExtensionsString = {
      [](void* s, Display*, int) -> const char* { return self(s)->glx_extensions(); }, this};
  identity_client_string_ = t.glXGetClientString;
  identity_server_string_ = t.glXQueryServerString;
  t.glXGetClientString = {[](void* s, Display* d, int name) -> const char* {
                            if (name == kGLX_EXTENSIONS) return self(s)->glx_extensions();
                            return self(s)->identity_client_string_(d, name);
                          },
                          this};
  t.glXQueryServerString = {[](void* s, Display* d, int screen, int name) -> const char* {
                              if (name == kGLX_EXTENSIONS) return self(s)->glx_extensions();
                              return self(s)->identity_server_string_(d, screen, name);
                            },
                            this};
  // The interval is kept for glXQueryDrawable; the servers swap at once whatever it is.
  t.glXSwapIntervalEXT = {[](void* s, Display*, GLXDrawable w, int interval) {
                            std::lock_guard lock(self(s)->drawables_->mu);
                            self(s)->drawables_->swap_interval[w] =
                                std::clamp(interval, -kMaxSwapInterval, kMaxSwapInterval);
                          },
                          this};
  t.glXChooseVisual = {[](void*, Display* d, int screen, int*) -> XVisualInfo* {
                         return glx::default_visual(d, screen);
                       },
                       this};
  t.glXGetConfig = {[](void* s, Display* d, XVisualInfo*, int attrib, int* v) -> int {
                      *v = self(s)->configs_.richest().attrib(attrib, visual_id(d));
                      return 0;
                    },
                    this};
  t.glXChooseFBConfig = {[](void* s, Display*, int, const int* a, int* n) -> GLXFBConfig* {
                           return self(s)->configs_.choose(a, n);
                         },
                         this};
  t.glXGetFBConfigs = {
      [](void* s, Display*, int, int* n) -> GLXFBConfig* { return self(s)->configs_.all(n); },
      this};
  t.glXGetFBConfigAttrib = {[](void* s, Display* d, GLXFBConfig c, int attrib, int* v) -> int {
                              const FbConfig* f = self(s)->configs_.find(c);
                              if (!f) return 9;  // GLX_BAD_FBCONFIG
                              *v = f->attrib(attrib, visual_id(d));
                              return 0;
                            },
                            this};
  t.glXGetVisualFromFBConfig = {[](void*, Display* d, GLXFBConfig) -> XVisualInfo* {
                                  return glx::default_visual(d, DefaultScreen(d));
                                },
                                this};
  t.glXCreateContext = {[](void* s, Display*, XVisualInfo*, GLXContext share, Bool) -> GLXContext {
                          return self(s)->create_context(self(s)->configs_.richest(), share, 0, 0,
                                                         0);
                        },
                        this};
  t.glXCreateNewContext = {
      [](void* s, Display* d, GLXFBConfig c, int, GLXContext share, Bool) -> GLXContext {
        const FbConfig* f = self(s)->configs_.find(c);
        if (!f) {
          glx::raise_error(d, kX_GLXCreateNewContext, kGLXBadFBConfig, 0);
          return nullptr;
        }
        return self(s)->create_context(*f, share, 0, 0, 0);
      },
      this};
  t.glXCreateContextAttribsARB = {
      [](void* s, Display* d, GLXFBConfig c, GLXContext share, Bool, const int* a) -> GLXContext {
        return self(s)->create_context_attribs(d, c, share, a);
      },
      this};
  t.glXDestroyContext = {[](void* s, Display*, GLXContext c) { self(s)->destroy_context(c); },
                         this};
  t.glXMakeCurrent = {[](void* s, Display* d, GLXDrawable w, GLXContext c) -> Bool {
                        self(s)->make_current(d, w, w, c);
                        return True;
                      },
                      this};
  t.glXMakeContextCurrent = {
      [](void* s, Display* d, GLXDrawable w, GLXDrawable r, GLXContext c) -> Bool {
        self(s)->make_current(d, w, r, c);
        return True;
      },
      this};
  // GLX: a swap of a GLX pixmap exchanges no buffers; its implied flush gives the X pixmap
  // the picture.
  t.glXSwapBuffers = {[](void* s, Display* d, GLXDrawable w) {
                        if (!self(s)->is_pixmap(w)) return self(s)->swap(d, w);
                        if (self(s)->cur_ctx_ && w == self(s)->cur_draw_) self(s)->pixmap_done(w);
                      },
                      this};
  t.glXGetCurrentContext = {[](void* s) -> GLXContext { return self(s)->cur_ctx_; }, this};
  t.glXGetCurrentDrawable = {[](void* s) -> GLXDrawable { return self(s)->cur_draw_; }, this};
  t.glXGetCurrentReadDrawable = {[](void* s) -> GLXDrawable { return self(s)->cur_read_; }, this};
  t.glXGetCurrentDisplay = {[](void* s) -> Display* { return self(s)->cur_dpy_; }, this};
  t.glXWaitGL = {[](void* s) {
                   self(s)->finish();
                   if (self(s)->cur_ctx_) self(s)->pixmap_done(self(s)->cur_draw_);
                 },
                 this};
  t.glXWaitX = {[](void*) {}, this};
  // A GLXWindow is the X window itself; its config is remembered for glXQueryDrawable.
  t.glXCreateWindow = {[](void* s, Display*, GLXFBConfig c, Window w, const int*) -> GLXWindow {
                         std::lock_guard lock(self(s)->drawables_->mu);
                         self(s)->drawables_->window_config[w] = self(s)->config_of(c).id;
                         return w;
                       },
                       this};
  t.glXDestroyWindow = {[](void* s, Display* d, GLXWindow w) {
                          bool known;
                          {
                            std::lock_guard lock(self(s)->drawables_->mu);
                            known = self(s)->drawables_->window_config.erase(w) != 0;
                          }
                          // GLX: a GLX window never made, or whose X window is gone, is
                          // GLXBadWindow (the server window goes either way).
                          if (!known || !window_exists(d, w))
                            glx::raise_error(d, kX_GLXDestroyWindow, kGLXBadWindow, w);
                          self(s)->drawable_destroyed(w);
                        },
                        this};
  install_pixmaps(t);
  install_query_renderer(t);
  t.glXCreatePbuffer = {[](void* s, Display* d, GLXFBConfig c, const int* a) -> GLXPbuffer {
                          return self(s)->create_pbuffer(d, c, 0, 0, a);
                        },
                        this};
  t.glXDestroyPbuffer = {[](void* s, Display* d, GLXPbuffer p) { self(s)->destroy_pbuffer(d, p); },
                         this};
  t.glXCreateGLXPbufferSGIX = {
      [](void* s, Display* d, GLXFBConfigSGIX c, unsigned int w, unsigned int h,
         int* a) -> GLXPbufferSGIX { return self(s)->create_pbuffer(d, c, int(w), int(h), a); },
      this};
  t.glXDestroyGLXPbufferSGIX = {
      [](void* s, Display* d, GLXPbufferSGIX p) { self(s)->destroy_pbuffer(d, p); }, this};
  t.glXQueryGLXPbufferSGIX = {[](void* s, Display* d, GLXPbufferSGIX p, int attr, unsigned int* v) {
                                if (!self(s)->pbuffer_attrib(p, attr, v))
                                  glx::raise_error(d, kX_GLXGetDrawableAttributes, kGLXBadPbuffer,
                                                   p);
                              },
                              this};
  t.glXQueryDrawable = {
      [](void* s, Display* d, GLXDrawable w, int attr, unsigned int* v) {
        if (!w) return glx::raise_error(d, kX_GLXGetDrawableAttributes, kGLXBadDrawable, w);
        if (attr == kGLX_SWAP_INTERVAL || attr == kGLX_LATE_SWAPS_TEAR) {
          std::lock_guard lock(self(s)->drawables_->mu);
          auto it = self(s)->drawables_->swap_interval.find(w);
          // GLX_EXT_swap_control: a drawable's interval is 1 until the program sets one.
          const int interval = it == self(s)->drawables_->swap_interval.end() ? 1 : it->second;
          *v = attr == kGLX_SWAP_INTERVAL ? unsigned(std::abs(interval)) : interval < 0;
          return;
        }
        if (attr == kGLX_MAX_SWAP_INTERVAL) {
          *v = kMaxSwapInterval;
          return;
        }
        if (attr == kGLX_BACK_BUFFER_AGE) {
          *v = 0;
          return;
        }
        if (self(s)->pbuffer_attrib(w, attr, v) || self(s)->pixmap_attrib(w, attr, v)) return;
        int width, height;
        self(s)->drawable_size(d, w, &width, &height);
        switch (attr) {
          case kGLX_WIDTH:
            *v = unsigned(width);
            return;
          case kGLX_HEIGHT:
            *v = unsigned(height);
            return;
          case kGLX_FBCONFIG_ID: {
            // A GLXWindow's config; a plain X window's is the first config of its visual
            // (all configs here have the display's visual), as GLX finds it.
            std::lock_guard lock(self(s)->drawables_->mu);
            auto it = self(s)->drawables_->window_config.find(w);
            int n = 0;
            GLXFBConfig* all = self(s)->configs_.all(&n);
            const FbConfig* first = n > 0 ? self(s)->configs_.find(all[0]) : nullptr;
            XFree(all);
            *v = unsigned(it != self(s)->drawables_->window_config.end() ? it->second
                          : first                                        ? first->id
                                                                         : 0);
            return;
          }
        }
        *v = 0;
      },
      this};
}

}  // namespace tessera::pack
