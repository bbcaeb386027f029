#include "glx_frontend.h"

#include "local_glx.h"

namespace tessera::pack {
namespace {
// GLX tokens (glx.h) answered here; the FBConfig ones are in fb_configs.cpp.
constexpr int kGLX_WIDTH = 0x801D, kGLX_HEIGHT = 0x801E, kGLX_FBCONFIG_ID = 0x8013;
constexpr unsigned char kX_GLXGetDrawableAttributes = 29;
constexpr int kGLXBadDrawable = 2;
constexpr int kGLX_CONTEXT_MAJOR = 0x2091, kGLX_CONTEXT_MINOR = 0x2092,
              kGLX_CONTEXT_PROFILE_MASK = 0x9126, kGLX_CONTEXT_FLAGS = 0x2094,
              kGLX_CONTEXT_FORWARD_COMPATIBLE_BIT = 0x2, kCORE_BIT = 0x1;
}  // namespace

const char* GlxFrontend::glx_extensions() {
  std::call_once(extensions_once_, [&] {
    extensions_ = glx::kExtensions;
    // GLX_EXT_create_context_es_profile names the ES 3.x versions too (es2_profile only 2.0).
    if (makes_es())
      extensions_ += " GLX_EXT_create_context_es2_profile GLX_EXT_create_context_es_profile";
  });
  return extensions_.c_str();
}

void GlxFrontend::drawable_size(Display* d, GLXDrawable w, int* width, int* height) {
  int x, y;
  unsigned wd = 0, ht = 0, border, depth;
  ::Window root;
  if (d && w) XGetGeometry(d, w, &root, &x, &y, &wd, &ht, &border, &depth);
  *width = static_cast<int>(wd);
  *height = static_cast<int>(ht);
}

int GlxFrontend::visual_id(Display* d) {
  XVisualInfo* vi = glx::default_visual(d, d ? DefaultScreen(d) : 0);
  int id = vi ? static_cast<int>(vi->visualid) : 0;
  if (vi) XFree(vi);
  return id;
}

void GlxFrontend::make_current(Display* d, GLXDrawable w, GLXDrawable r, GLXContext c) {
  make_current_on_wire(d, w, r, c);
  cur_dpy_ = d;
  cur_draw_ = c ? w : 0;
  cur_read_ = c ? r : 0;
  cur_ctx_ = c;
}

void GlxFrontend::install_glx(DispatchTable& t) {
  glx::install_identity(t);
  t.glXQueryExtensionsString = {
      [](void* s, Display*, int) -> const char* { return self(s)->glx_extensions(); }, this};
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
      [](void* s, Display*, GLXFBConfig c, int, GLXContext share, Bool) -> GLXContext {
        return self(s)->create_context(self(s)->config_of(c), share, 0, 0, 0);
      },
      this};
  t.glXCreateContextAttribsARB = {
      [](void* s, Display*, GLXFBConfig c, GLXContext share, Bool, const int* a) -> GLXContext {
        int major = 0, minor = 0, profile = -1, flags = 0;
        for (; a && a[0]; a += 2) {
          if (a[0] == kGLX_CONTEXT_MAJOR) major = a[1];
          if (a[0] == kGLX_CONTEXT_MINOR) minor = a[1];
          if (a[0] == kGLX_CONTEXT_PROFILE_MASK) profile = a[1];
          if (a[0] == kGLX_CONTEXT_FLAGS) flags = a[1];
        }
        // GLX_ARB_create_context_profile: the default profile is core (for 3.2 and later,
        // where profiles exist). A forward-compatible GL 3.1 has no ARB_compatibility: the
        // core of its day, and what a core profile of 3.2 or later gives it on the server.
        if (profile >= 0 && es_profile(profile)) {
          // The server makes it as asked, or there is none (server_makes_es).
          profile = kES_BIT;
        } else if (profile < 0) {
          profile = major > 3 || (major == 3 && minor >= 2) ? kCORE_BIT : 0;
        }
        if (!es_profile(profile) && (flags & kGLX_CONTEXT_FORWARD_COMPATIBLE_BIT) && major == 3 &&
            minor == 1)
          profile = kCORE_BIT;
        // The flags travel in the profile's high 16 bits (overlay.toml, crCreateContext).
        profile = (profile & 0xFFFF) | int(unsigned(flags & 0xFFFF) << 16);
        return self(s)->create_context(self(s)->config_of(c), share, major, minor, profile);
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
  t.glXSwapBuffers = {[](void* s, Display* d, GLXDrawable w) { self(s)->swap(d, w); }, this};
  t.glXGetCurrentContext = {[](void* s) -> GLXContext { return self(s)->cur_ctx_; }, this};
  t.glXGetCurrentDrawable = {[](void* s) -> GLXDrawable { return self(s)->cur_draw_; }, this};
  t.glXGetCurrentReadDrawable = {[](void* s) -> GLXDrawable { return self(s)->cur_read_; }, this};
  t.glXGetCurrentDisplay = {[](void* s) -> Display* { return self(s)->cur_dpy_; }, this};
  t.glXWaitGL = {[](void* s) { self(s)->finish(); }, this};
  t.glXWaitX = {[](void*) {}, this};
  // A GLXWindow is the X window itself; its config is remembered for glXQueryDrawable.
  t.glXCreateWindow = {[](void* s, Display*, GLXFBConfig c, Window w, const int*) -> GLXWindow {
                         std::lock_guard lock(self(s)->drawables_mu_);
                         self(s)->window_config_[w] = self(s)->config_of(c).id;
                         return w;
                       },
                       this};
  t.glXDestroyWindow = {[](void* s, Display*, GLXWindow w) {
                          std::lock_guard lock(self(s)->drawables_mu_);
                          self(s)->window_config_.erase(w);
                        },
                        this};
  t.glXQueryDrawable = {
      [](void* s, Display* d, GLXDrawable w, int attr, unsigned int* v) {
        if (!w) return glx::raise_error(d, kX_GLXGetDrawableAttributes, kGLXBadDrawable, w);
        int width, height;
        drawable_size(d, w, &width, &height);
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
            std::lock_guard lock(self(s)->drawables_mu_);
            auto it = self(s)->window_config_.find(w);
            int n = 0;
            GLXFBConfig* all = self(s)->configs_.all(&n);
            const FbConfig* first = n > 0 ? self(s)->configs_.find(all[0]) : nullptr;
            XFree(all);
            *v = unsigned(it != self(s)->window_config_.end() ? it->second : first ? first->id : 0);
            return;
          }
        }
        *v = 0;
      },
      this};
}

}  // namespace tessera::pack
