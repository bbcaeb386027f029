// EGL on X11 for programs that draw through EGL (es2gears, es2_info, glmark2-es2,
// xscreensaver's hacks), emulated on the faker's own GLX, as VirtualGL 3.1 emulates EGL/X11:
// an EGL display is the program's X display, a window surface its X window, a config one of
// the double-buffered window FBConfigs the chain offers, a context one made with
// glXCreateContextAttribsARB (for EGL_OPENGL_ES_API with GLX_CONTEXT_ES2_PROFILE_BIT_EXT).
// So whatever the chain does with GLX (pack, tilesort, passthrough) EGL programs get, and the
// SPUs know nothing of EGL. Platforms other than X11 (Wayland, GBM, devices) get
// EGL_NO_DISPLAY, so that a program can fall back; pbuffer and pixmap surfaces are not
// offered (no config has their bits) until the GLX side has them.

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <dlfcn.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "faker_egl.h"
#include "tessera/log.h"
#include "tessera/spu/x_errors_aside.h"

namespace tessera::faker::egl {

// A window surface is the X window (the GLX drawable is the window itself); pbuffer and
// pixmap surfaces are GLX pbuffers and pixmaps, made and destroyed with the surface.
struct Surf {
  enum Kind { kWindow, kPbuffer, kPixmap };
  Dpy* dpy;
  EGLConfig config;
  GLXDrawable drawable;
  Kind kind = kWindow;
  bool largest = false;
};

struct Ctx {
  Dpy* dpy;
  EGLConfig config;
  EGLenum api;
  int major;
  GLXContext glx;
};

struct Registry {
  std::mutex mu;
  std::map<Display*, Dpy*> by_native;
  std::set<Dpy*> displays;
  std::set<Surf*> surfaces;
  std::set<Ctx*> contexts;
};

Registry& reg() {
  // Never destroyed: EGL objects may be used while the process exits.
  static Registry* r = new Registry;
  return *r;
}

thread_local Current t_cur;

const OwnGlx& glx() {
  static const OwnGlx g = [] {
    Dl_info info{};
    dladdr(reinterpret_cast<void*>(&glx), &info);
    // Already loaded: this only takes a handle on the faker, whose symbols dlsym then
    // searches first.
    void* self = info.dli_fname ? dlopen(info.dli_fname, RTLD_NOW | RTLD_NOLOAD) : nullptr;
    auto get = [&](auto& fn, const char* name) {
      fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(self ? dlsym(self, name)
                                                                        : nullptr);
      if (!fn) {
        tessera::log_error(std::string("EGL: the faker's own ") + name +
                           " cannot be found; EGL cannot work");
        std::abort();
      }
    };
    OwnGlx o{};
    get(o.GetFBConfigs, "glXGetFBConfigs");
    get(o.GetFBConfigAttrib, "glXGetFBConfigAttrib");
    get(o.QueryExtensionsString, "glXQueryExtensionsString");
    get(o.CreateContextAttribsARB, "glXCreateContextAttribsARB");
    get(o.DestroyContext, "glXDestroyContext");
    get(o.MakeContextCurrent, "glXMakeContextCurrent");
    get(o.SwapBuffers, "glXSwapBuffers");
    get(o.WaitGL, "glXWaitGL");
    get(o.GetProcAddressARB, "glXGetProcAddressARB");
    get(o.CreatePbuffer, "glXCreatePbuffer");
    get(o.DestroyPbuffer, "glXDestroyPbuffer");
    get(o.CreatePixmap, "glXCreatePixmap");
    get(o.DestroyPixmap, "glXDestroyPixmap");
    get(o.QueryDrawable, "glXQueryDrawable");
    return o;
  }();
  return g;
}

Dpy* display(EGLDisplay d, bool initialized) {
  std::lock_guard lock(reg().mu);
  auto* p = static_cast<Dpy*>(d);
  if (!reg().displays.count(p)) return fail_with<Dpy*>(EGL_BAD_DISPLAY, nullptr);
  if (initialized && !p->initialized) return fail_with<Dpy*>(EGL_NOT_INITIALIZED, nullptr);
  return p;
}

int config_index(const Dpy& d, EGLConfig c) {
  auto i = static_cast<std::int64_t>(reinterpret_cast<std::uintptr_t>(c)) - 1;
  return i >= 0 && i < std::int64_t(d.configs.size()) ? int(i) : -1;
}
EGLConfig config_handle(int index) {
  return reinterpret_cast<EGLConfig>(static_cast<std::uintptr_t>(index + 1));
}

}  // namespace tessera::faker::egl

namespace {

using namespace tessera::faker::egl;

constexpr int kGlxContextMajor = 0x2091, kGlxContextMinor = 0x2092, kGlxContextFlags = 0x2094,
              kGlxProfileMask = 0x9126, kGlxCoreBit = 1, kGlxCompatibilityBit = 2, kGlxEsBit = 4;

Surf* surface(Dpy* d, EGLSurface s) {
  std::lock_guard lock(reg().mu);
  auto* p = static_cast<Surf*>(s);
  if (!reg().surfaces.count(p) || p->dpy != d) return fail_with<Surf*>(EGL_BAD_SURFACE, nullptr);
  return p;
}

Ctx* context(Dpy* d, EGLContext c) {
  std::lock_guard lock(reg().mu);
  auto* p = static_cast<Ctx*>(c);
  if (!reg().contexts.count(p) || p->dpy != d) return fail_with<Ctx*>(EGL_BAD_CONTEXT, nullptr);
  return p;
}

EGLDisplay display_for(Display* native) {
  Display* x = native ? native : XOpenDisplay(nullptr);
  if (!x) return fail_with<EGLDisplay>(EGL_BAD_PARAMETER, EGL_NO_DISPLAY);
  std::lock_guard lock(reg().mu);
  Dpy*& d = reg().by_native[native];
  if (!d) {
    d = new Dpy;
    d->x = x;
    reg().displays.insert(d);
  }
  t_cur.error = EGL_SUCCESS;
  return d;
}

EGLSurface add_surface(Surf* s) {
  std::lock_guard lock(reg().mu);
  reg().surfaces.insert(s);
  t_cur.error = EGL_SUCCESS;
  return s;
}

EGLSurface make_window_surface(EGLDisplay dpy, EGLConfig config, Window w) {
  Dpy* d = display(dpy);
  if (!d) return EGL_NO_SURFACE;
  if (config_index(*d, config) < 0) return fail_with<EGLSurface>(EGL_BAD_CONFIG, EGL_NO_SURFACE);
  if (!w) return fail_with<EGLSurface>(EGL_BAD_NATIVE_WINDOW, EGL_NO_SURFACE);
  {
    // EGL 1.5, 3.5.1: a window that has a surface already gets no second one.
    std::lock_guard lock(reg().mu);
    for (const Surf* s : reg().surfaces)
      if (s->dpy == d && s->kind == Surf::kWindow && s->drawable == w)
        return fail_with<EGLSurface>(EGL_BAD_ALLOC, EGL_NO_SURFACE);
  }
  return add_surface(new Surf{d, config, w});
}

// A surface attribute list's entries that any surface kind may carry and that change
// nothing here; false (EGL_BAD_ATTRIBUTE or EGL_BAD_MATCH set) for ones that ask for what no
// config has.
bool common_surface_attrib(EGLint name, EGLint value) {
  switch (name) {
    case EGL_GL_COLORSPACE:
      if (value == EGL_GL_COLORSPACE_LINEAR) return true;
      return fail(EGL_BAD_MATCH);  // no config is sRGB-capable
    case EGL_VG_COLORSPACE:
    case EGL_VG_ALPHA_FORMAT:
      return true;  // OpenVG's: no OpenVG here, nothing to honour
    case EGL_RENDER_BUFFER:
      return true;  // a hint (EGL 1.5, 3.5.1)
  }
  return fail(EGL_BAD_ATTRIBUTE);
}

EGLSurface make_pbuffer_surface(EGLDisplay dpy, EGLConfig config, const EGLint* attribs) {
  Dpy* d = display(dpy);
  if (!d) return EGL_NO_SURFACE;
  const int ci = config_index(*d, config);
  if (ci < 0) return fail_with<EGLSurface>(EGL_BAD_CONFIG, EGL_NO_SURFACE);
  EGLint width = 0, height = 0;
  bool largest = false;
  for (const EGLint* a = attribs; a && a[0] != EGL_NONE; a += 2) {
    switch (a[0]) {
      case EGL_WIDTH:
        width = a[1];
        break;
      case EGL_HEIGHT:
        height = a[1];
        break;
      case EGL_LARGEST_PBUFFER:
        largest = a[1] != EGL_FALSE;
        break;
      case EGL_TEXTURE_FORMAT:
      case EGL_TEXTURE_TARGET:
        // No config binds to a texture (EGL_BIND_TO_TEXTURE_RGB(A) false).
        if (a[1] != EGL_NO_TEXTURE) return fail_with<EGLSurface>(EGL_BAD_MATCH, EGL_NO_SURFACE);
        break;
      case EGL_MIPMAP_TEXTURE:
        break;
      default:
        if (!common_surface_attrib(a[0], a[1])) return EGL_NO_SURFACE;
    }
  }
  if (width < 0 || height < 0) return fail_with<EGLSurface>(EGL_BAD_PARAMETER, EGL_NO_SURFACE);
  if (!largest && (width > kMaxPbufferSide || height > kMaxPbufferSide))
    return fail_with<EGLSurface>(EGL_BAD_ALLOC, EGL_NO_SURFACE);
  const int glx_attribs[] = {
      GLX_PBUFFER_WIDTH, width, GLX_PBUFFER_HEIGHT, height, GLX_LARGEST_PBUFFER, largest, 0};
  // GLX's failures are X errors; EGL's are its error codes, so none reaches the program.
  GLXPbuffer p = tessera::with_x_errors_aside(
      [&] { return glx().CreatePbuffer(d->x, d->configs[std::size_t(ci)], glx_attribs); });
  if (!p) return fail_with<EGLSurface>(EGL_BAD_ALLOC, EGL_NO_SURFACE);
  return add_surface(new Surf{d, config, p, Surf::kPbuffer, largest});
}

EGLSurface make_pixmap_surface(EGLDisplay dpy, EGLConfig config, Pixmap pixmap,
                               const std::vector<std::pair<EGLint, EGLint>>& attribs) {
  Dpy* d = display(dpy);
  if (!d) return EGL_NO_SURFACE;
  const int ci = config_index(*d, config);
  if (ci < 0) return fail_with<EGLSurface>(EGL_BAD_CONFIG, EGL_NO_SURFACE);
  for (auto [name, value] : attribs)
    if (!common_surface_attrib(name, value)) return EGL_NO_SURFACE;
  if (!pixmap) return fail_with<EGLSurface>(EGL_BAD_NATIVE_PIXMAP, EGL_NO_SURFACE);
  GLXPixmap p = tessera::with_x_errors_aside(
      [&] { return glx().CreatePixmap(d->x, d->configs[std::size_t(ci)], pixmap, nullptr); });
  // No such pixmap, or one of another depth than the config's visual.
  if (!p) return fail_with<EGLSurface>(EGL_BAD_NATIVE_PIXMAP, EGL_NO_SURFACE);
  return add_surface(new Surf{d, config, p, Surf::kPixmap});
}

}  // namespace

TESSERA_EGL_EXPORT EGLint eglGetError(void) {
  EGLint e = t_cur.error;
  t_cur.error = EGL_SUCCESS;
  return e;
}

TESSERA_EGL_EXPORT EGLDisplay eglGetDisplay(EGLNativeDisplayType native) {
  // Only X11 is served: the native display is taken as the program's X Display.
  return display_for(reinterpret_cast<Display*>(native));
}

TESSERA_EGL_EXPORT EGLDisplay eglGetPlatformDisplay(EGLenum platform, void* native,
                                                    const EGLAttrib*) {
  if (platform == EGL_PLATFORM_X11_KHR) return display_for(static_cast<Display*>(native));
  tessera::faker::log_once(
      "eglGetPlatformDisplay" + std::to_string(platform),
      "eglGetPlatformDisplay: platform 0x" +
          [&] {
            char b[16];
            std::snprintf(b, sizeof b, "%X", platform);
            return std::string(b);
          }() +
          " is not one Tessera serves (X11 only); EGL_NO_DISPLAY");
  return fail_with<EGLDisplay>(EGL_BAD_PARAMETER, EGL_NO_DISPLAY);
}

TESSERA_EGL_EXPORT EGLDisplay eglGetPlatformDisplayEXT(EGLenum platform, void* native,
                                                       const EGLint*) {
  return eglGetPlatformDisplay(platform, native, nullptr);
}

TESSERA_EGL_EXPORT EGLBoolean eglInitialize(EGLDisplay dpy, EGLint* major, EGLint* minor) {
  Dpy* d = display(dpy, false);
  if (!d) return EGL_FALSE;
  if (!d->initialized) {
    int n = 0;
    GLXFBConfig* all = glx().GetFBConfigs(d->x, DefaultScreen(d->x), &n);
    d->configs.clear();
    for (int i = 0; all && i < n; ++i) {
      int dbl = 0, drawable = 0, render = 0;
      glx().GetFBConfigAttrib(d->x, all[i], GLX_DOUBLEBUFFER, &dbl);
      glx().GetFBConfigAttrib(d->x, all[i], GLX_DRAWABLE_TYPE, &drawable);
      glx().GetFBConfigAttrib(d->x, all[i], GLX_RENDER_TYPE, &render);
      // EGL window surfaces are back-buffered; single-buffered GLX configs have no EGL form.
      if (dbl && (drawable & GLX_WINDOW_BIT) && (render & GLX_RGBA_BIT))
        d->configs.push_back(all[i]);
    }
    if (all) XFree(all);
    const char* ext = glx().QueryExtensionsString(d->x, DefaultScreen(d->x));
    d->es = ext && std::strstr(ext, "GLX_EXT_create_context_es2_profile");
    if (d->configs.empty()) return fail(EGL_NOT_INITIALIZED);
    d->initialized = true;
  }
  if (major) *major = 1;
  if (minor) *minor = 5;
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglTerminate(EGLDisplay dpy) {
  // Handles stay valid (EGL allows it; the display itself lives for the process).
  Dpy* d = display(dpy, false);
  if (!d) return EGL_FALSE;
  d->initialized = false;
  return ok();
}

TESSERA_EGL_EXPORT const char* eglQueryString(EGLDisplay dpy, EGLint name) {
  if (dpy == EGL_NO_DISPLAY) {
    if (name == EGL_EXTENSIONS)
      return "EGL_EXT_client_extensions EGL_EXT_platform_base EGL_KHR_platform_x11 "
             "EGL_EXT_platform_x11 EGL_KHR_client_get_all_proc_addresses";
    if (name == EGL_VERSION) return "1.5 Tessera";
    return fail_with<const char*>(EGL_BAD_DISPLAY, nullptr);
  }
  Dpy* d = display(dpy);
  if (!d) return nullptr;
  t_cur.error = EGL_SUCCESS;
  switch (name) {
    case EGL_VENDOR:
      return "Tessera";
    case EGL_VERSION:
      return "1.5 Tessera";
    case EGL_CLIENT_APIS:
      return d->es ? "OpenGL OpenGL_ES" : "OpenGL";
    case EGL_EXTENSIONS:
      // The platform extensions are client extensions: EGL_EXT_client_extensions says a
      // display's list repeats none of them.
      return "EGL_KHR_create_context EGL_KHR_surfaceless_context EGL_KHR_no_config_context "
             "EGL_KHR_get_all_proc_addresses";
  }
  return fail_with<const char*>(EGL_BAD_PARAMETER, nullptr);
}

TESSERA_EGL_EXPORT EGLSurface eglCreateWindowSurface(EGLDisplay dpy, EGLConfig config,
                                                     EGLNativeWindowType win, const EGLint*) {
  return make_window_surface(dpy, config, static_cast<Window>(win));
}

TESSERA_EGL_EXPORT EGLSurface eglCreatePlatformWindowSurface(EGLDisplay dpy, EGLConfig config,
                                                             void* native, const EGLAttrib*) {
  // On X11 the native window is a pointer to the Window (EGL_KHR_platform_x11).
  return make_window_surface(dpy, config, native ? *static_cast<Window*>(native) : 0);
}

TESSERA_EGL_EXPORT EGLSurface eglCreatePlatformWindowSurfaceEXT(EGLDisplay dpy, EGLConfig config,
                                                                void* native, const EGLint*) {
  return eglCreatePlatformWindowSurface(dpy, config, native, nullptr);
}

TESSERA_EGL_EXPORT EGLSurface eglCreatePbufferSurface(EGLDisplay dpy, EGLConfig config,
                                                      const EGLint* attribs) {
  return make_pbuffer_surface(dpy, config, attribs);
}

TESSERA_EGL_EXPORT EGLSurface eglCreatePixmapSurface(EGLDisplay dpy, EGLConfig config,
                                                     EGLNativePixmapType pixmap,
                                                     const EGLint* attribs) {
  return make_pixmap_surface(dpy, config, static_cast<Pixmap>(pixmap), pairs(attribs));
}

TESSERA_EGL_EXPORT EGLSurface eglCreatePlatformPixmapSurface(EGLDisplay dpy, EGLConfig config,
                                                             void* native,
                                                             const EGLAttrib* attribs) {
  // On X11 the native pixmap is a pointer to the Pixmap (EGL_KHR_platform_x11).
  return make_pixmap_surface(dpy, config, native ? *static_cast<Pixmap*>(native) : 0,
                             pairs(attribs));
}

TESSERA_EGL_EXPORT EGLSurface eglCreatePlatformPixmapSurfaceEXT(EGLDisplay dpy, EGLConfig config,
                                                                void* native,
                                                                const EGLint* attribs) {
  return make_pixmap_surface(dpy, config, native ? *static_cast<Pixmap*>(native) : 0,
                             pairs(attribs));
}

TESSERA_EGL_EXPORT EGLBoolean eglDestroySurface(EGLDisplay dpy, EGLSurface s) {
  Dpy* d = display(dpy);
  Surf* p = d ? surface(d, s) : nullptr;
  if (!p) return EGL_FALSE;
  // The GLX drawable goes now; its server window stays while a context has it current.
  if (p->kind == Surf::kPbuffer) glx().DestroyPbuffer(d->x, p->drawable);
  if (p->kind == Surf::kPixmap) glx().DestroyPixmap(d->x, p->drawable);
  std::lock_guard lock(reg().mu);
  reg().surfaces.erase(p);
  // A surface current somewhere stays usable there until released (EGL 1.5, 3.5.5): the
  // memory is kept, only the handle is gone.
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglQuerySurface(EGLDisplay dpy, EGLSurface s, EGLint attr,
                                              EGLint* value) {
  Dpy* d = display(dpy);
  Surf* p = d ? surface(d, s) : nullptr;
  if (!p) return EGL_FALSE;
  EGLint v = 0;
  switch (attr) {
    case EGL_WIDTH:
    case EGL_HEIGHT: {
      // GLX answers a window's from X, a pbuffer's and pixmap's from what it made.
      unsigned size = 0;
      glx().QueryDrawable(d->x, p->drawable, attr == EGL_WIDTH ? GLX_WIDTH : GLX_HEIGHT, &size);
      v = EGLint(size);
      break;
    }
    case EGL_CONFIG_ID:
      v = config_index(*d, p->config) + 1;
      break;
    case EGL_RENDER_BUFFER:
      v = p->kind == Surf::kPixmap ? EGL_SINGLE_BUFFER : EGL_BACK_BUFFER;
      break;
    case EGL_SWAP_BEHAVIOR:
      v = EGL_BUFFER_DESTROYED;
      break;
    case EGL_MULTISAMPLE_RESOLVE:
      v = EGL_MULTISAMPLE_RESOLVE_DEFAULT;
      break;
    case EGL_HORIZONTAL_RESOLUTION:
    case EGL_VERTICAL_RESOLUTION:
    case EGL_PIXEL_ASPECT_RATIO:
      v = EGL_UNKNOWN;
      break;
    case EGL_TEXTURE_FORMAT:
    case EGL_TEXTURE_TARGET:
      v = EGL_NO_TEXTURE;
      break;
    case EGL_GL_COLORSPACE:
      v = EGL_GL_COLORSPACE_LINEAR;
      break;
    case EGL_LARGEST_PBUFFER:
      v = p->largest;
      break;
    case EGL_MIPMAP_TEXTURE:
    case EGL_MIPMAP_LEVEL:
      v = 0;
      break;
    default:
      return fail(EGL_BAD_ATTRIBUTE);
  }
  if (value) *value = v;
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglSurfaceAttrib(EGLDisplay dpy, EGLSurface s, EGLint attr,
                                               EGLint value) {
  Dpy* d = display(dpy);
  if (!d || !surface(d, s)) return EGL_FALSE;
  if (attr == EGL_SWAP_BEHAVIOR && value == EGL_BUFFER_DESTROYED) return ok();
  if (attr == EGL_MULTISAMPLE_RESOLVE && value == EGL_MULTISAMPLE_RESOLVE_DEFAULT) return ok();
  if (attr == EGL_MIPMAP_LEVEL) return ok();
  return fail(EGL_BAD_MATCH);
}

TESSERA_EGL_EXPORT EGLBoolean eglBindAPI(EGLenum api) {
  if (api != EGL_OPENGL_API && api != EGL_OPENGL_ES_API) return fail(EGL_BAD_PARAMETER);
  t_cur.api = api;
  return ok();
}

TESSERA_EGL_EXPORT EGLenum eglQueryAPI(void) {
  return t_cur.api;
}

TESSERA_EGL_EXPORT EGLContext eglCreateContext(EGLDisplay dpy, EGLConfig config, EGLContext share,
                                               const EGLint* attribs) {
  Dpy* d = display(dpy);
  if (!d) return EGL_NO_CONTEXT;
  // EGL_KHR_no_config_context: a context without a config draws into any surface.
  if (config == EGL_NO_CONFIG_KHR) config = config_handle(0);
  int ci = config_index(*d, config);
  if (ci < 0) return fail_with<EGLContext>(EGL_BAD_CONFIG, EGL_NO_CONTEXT);
  Ctx* shared = nullptr;
  if (share != EGL_NO_CONTEXT && !(shared = context(d, share))) return EGL_NO_CONTEXT;
  const EGLenum api = t_cur.api;
  int major = 1, minor = 0, flags = 0;
  int profile = api == EGL_OPENGL_ES_API ? kGlxEsBit : -1;
  int profile_mask = 0;  // EGL_CONTEXT_OPENGL_PROFILE_MASK as given, if it is
  bool profile_given = false;
  // Read pair by pair, stopping at the first name not known: a list with a bad name may
  // have no proper end after it (piglit's egl_khr_create_context "invalid attribute").
  for (const EGLint* a = attribs; a && a[0] != EGL_NONE; a += 2) {
    const EGLint v = a[1];
    switch (a[0]) {
      case EGL_CONTEXT_MAJOR_VERSION:
        major = v;
        break;  // = EGL_CONTEXT_CLIENT_VERSION
      case EGL_CONTEXT_MINOR_VERSION:
        minor = v;
        break;
      case EGL_CONTEXT_OPENGL_PROFILE_MASK:
        profile_mask = v;
        profile_given = api == EGL_OPENGL_API;
        break;
      case EGL_CONTEXT_FLAGS_KHR: {
        // EGL_KHR_create_context: unknown bits are EGL_BAD_ATTRIBUTE; OpenGL ES has the
        // debug bit only.
        const int known = api == EGL_OPENGL_ES_API ? 1 : 7;
        if (v & ~known) return fail_with<EGLContext>(EGL_BAD_ATTRIBUTE, EGL_NO_CONTEXT);
        flags |= v;
        break;  // debug, forward-compatible, robust
      }
      case EGL_CONTEXT_OPENGL_DEBUG:
        flags |= v ? 1 : 0;
        break;
      case EGL_CONTEXT_OPENGL_FORWARD_COMPATIBLE:
        flags |= v ? 2 : 0;
        break;
      case EGL_CONTEXT_OPENGL_ROBUST_ACCESS:
        flags |= v ? 4 : 0;
        break;
      case EGL_CONTEXT_OPENGL_RESET_NOTIFICATION_STRATEGY:
      case EGL_CONTEXT_OPENGL_NO_ERROR_KHR:
      case EGL_CONTEXT_PRIORITY_LEVEL_IMG:
        break;
      default:
        return fail_with<EGLContext>(EGL_BAD_ATTRIBUTE, EGL_NO_CONTEXT);
    }
  }
  if (profile_given) {
    // Only for GL 3.2 and later, where profiles exist: exactly one of core and
    // compatibility, else EGL_BAD_MATCH (EGL_KHR_create_context).
    const bool has_profiles = major > 3 || (major == 3 && minor >= 2);
    const int core = EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
              compat = EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT;
    if (has_profiles && profile_mask != core && profile_mask != compat)
      return fail_with<EGLContext>(EGL_BAD_MATCH, EGL_NO_CONTEXT);
    profile = profile_mask & core ? kGlxCoreBit : kGlxCompatibilityBit;
  }
  if (api == EGL_OPENGL_ES_API && (!d->es || major < 2)) {
    tessera::faker::log_once("egl-es" + std::to_string(major),
                             "eglCreateContext: OpenGL ES " + std::to_string(major) + "." +
                                 std::to_string(minor) +
                                 (d->es ? " is not offered (ES 2.0 to 3.2 are)"
                                        : " is not offered: the servers make no ES contexts") +
                                 "; EGL_BAD_MATCH");
    return fail_with<EGLContext>(EGL_BAD_MATCH, EGL_NO_CONTEXT);
  }
  // EGL's default GL profile is core for 3.2 and later, as GLX's is.
  if (profile < 0)
    profile = major > 3 || (major == 3 && minor >= 2) ? kGlxCoreBit : kGlxCompatibilityBit;
  // Robust access is not offered through GLX here (docs/architecture.md, "GLX extensions"):
  // asked of GLX it would be its BadValue.
  flags &= 3;
  const int glx_attribs[] = {kGlxContextMajor,
                             major,
                             kGlxContextMinor,
                             minor,
                             kGlxProfileMask,
                             profile,
                             kGlxContextFlags,
                             flags,
                             0};
  // A context GLX cannot make is its X error (BadMatch, GLXBadProfileARB); EGL's is
  // EGL_BAD_MATCH and no X error, so none reaches the program's handler meanwhile.
  GLXContext made = tessera::with_x_errors_aside([&] {
    return glx().CreateContextAttribsARB(d->x, d->configs[std::size_t(ci)],
                                         shared ? shared->glx : nullptr, True, glx_attribs);
  });
  if (!made) return fail_with<EGLContext>(EGL_BAD_MATCH, EGL_NO_CONTEXT);
  auto* c = new Ctx{d, config, api, major, made};
  std::lock_guard lock(reg().mu);
  reg().contexts.insert(c);
  t_cur.error = EGL_SUCCESS;
  return c;
}

TESSERA_EGL_EXPORT EGLBoolean eglDestroyContext(EGLDisplay dpy, EGLContext ctx) {
  Dpy* d = display(dpy);
  Ctx* c = d ? context(d, ctx) : nullptr;
  if (!c) return EGL_FALSE;
  glx().DestroyContext(d->x, c->glx);
  std::lock_guard lock(reg().mu);
  reg().contexts.erase(c);
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglMakeCurrent(EGLDisplay dpy, EGLSurface draw, EGLSurface read,
                                             EGLContext ctx) {
  Dpy* d = display(dpy);
  if (!d) return EGL_FALSE;
  if (ctx == EGL_NO_CONTEXT) {
    if (draw != EGL_NO_SURFACE || read != EGL_NO_SURFACE) return fail(EGL_BAD_MATCH);
    glx().MakeContextCurrent(d->x, 0, 0, nullptr);
    t_cur.ctx = nullptr;
    t_cur.draw = t_cur.read = nullptr;
    return ok();
  }
  Ctx* c = context(d, ctx);
  if (!c) return EGL_FALSE;
  // EGL_KHR_surfaceless_context: both surfaces none, or both given.
  if ((draw == EGL_NO_SURFACE) != (read == EGL_NO_SURFACE)) return fail(EGL_BAD_MATCH);
  Surf* ds = nullptr;
  Surf* rs = nullptr;
  if (draw != EGL_NO_SURFACE && (!(ds = surface(d, draw)) || !(rs = surface(d, read))))
    return EGL_FALSE;
  if (!glx().MakeContextCurrent(d->x, ds ? ds->drawable : 0, rs ? rs->drawable : 0, c->glx))
    return fail(EGL_BAD_ACCESS);
  t_cur.ctx = c;
  t_cur.draw = ds;
  t_cur.read = rs;
  return ok();
}

TESSERA_EGL_EXPORT EGLContext eglGetCurrentContext(void) {
  return t_cur.ctx ? t_cur.ctx : EGL_NO_CONTEXT;
}

TESSERA_EGL_EXPORT EGLSurface eglGetCurrentSurface(EGLint which) {
  if (which != EGL_DRAW && which != EGL_READ)
    return fail_with<EGLSurface>(EGL_BAD_PARAMETER, EGL_NO_SURFACE);
  Surf* s = which == EGL_DRAW ? t_cur.draw : t_cur.read;
  return s ? s : EGL_NO_SURFACE;
}

TESSERA_EGL_EXPORT EGLDisplay eglGetCurrentDisplay(void) {
  return t_cur.ctx ? t_cur.ctx->dpy : EGL_NO_DISPLAY;
}

TESSERA_EGL_EXPORT EGLBoolean eglQueryContext(EGLDisplay dpy, EGLContext ctx, EGLint attr,
                                              EGLint* value) {
  Dpy* d = display(dpy);
  Ctx* c = d ? context(d, ctx) : nullptr;
  if (!c) return EGL_FALSE;
  EGLint v = 0;
  switch (attr) {
    case EGL_CONFIG_ID:
      v = config_index(*d, c->config) + 1;
      break;
    case EGL_CONTEXT_CLIENT_TYPE:
      v = EGLint(c->api);
      break;
    case EGL_CONTEXT_CLIENT_VERSION:
      v = c->major;
      break;
    case EGL_RENDER_BUFFER:
      v = t_cur.ctx == c && t_cur.draw ? EGL_BACK_BUFFER : EGL_NONE;
      break;
    default:
      return fail(EGL_BAD_ATTRIBUTE);
  }
  if (value) *value = v;
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglSwapBuffers(EGLDisplay dpy, EGLSurface s) {
  Dpy* d = display(dpy);
  Surf* p = d ? surface(d, s) : nullptr;
  if (!p) return EGL_FALSE;
  if (!t_cur.ctx || t_cur.draw != p) return fail(EGL_BAD_SURFACE);
  // EGL 1.5, 3.10.1: no effect on a pbuffer or pixmap surface (GLX's swap of a pixmap only
  // flushes, which puts the picture into the X pixmap).
  if (p->kind == Surf::kPbuffer) return ok();
  glx().SwapBuffers(d->x, p->drawable);
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglSwapInterval(EGLDisplay dpy, EGLint) {
  // Swaps are paced by the servers (pack.swap_sync), not by the display's refresh.
  if (!display(dpy)) return EGL_FALSE;
  if (!t_cur.ctx) return fail(EGL_BAD_CONTEXT);
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglWaitClient(void) {
  if (t_cur.ctx) glx().WaitGL();
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglWaitGL(void) {
  return eglWaitClient();
}

TESSERA_EGL_EXPORT EGLBoolean eglWaitNative(EGLint) {
  if (t_cur.ctx) XSync(t_cur.ctx->dpy->x, False);
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglReleaseThread(void) {
  if (t_cur.ctx) eglMakeCurrent(t_cur.ctx->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  t_cur = Current{};
  return EGL_TRUE;
}

TESSERA_EGL_EXPORT EGLBoolean eglBindTexImage(EGLDisplay, EGLSurface, EGLint) {
  return fail(EGL_BAD_SURFACE);
}

TESSERA_EGL_EXPORT EGLBoolean eglReleaseTexImage(EGLDisplay, EGLSurface, EGLint) {
  return fail(EGL_BAD_SURFACE);
}

TESSERA_EGL_EXPORT EGLBoolean eglCopyBuffers(EGLDisplay, EGLSurface, EGLNativePixmapType) {
  return fail(EGL_BAD_NATIVE_PIXMAP);
}

TESSERA_EGL_EXPORT __eglMustCastToProperFunctionPointerType eglGetProcAddress(const char* name);

namespace {

struct EglProc {
  const char* name;
  void* fn;
};

#define TESSERA_EGL_PROC(n) \
  { #n, reinterpret_cast < void*>(&n) }
const EglProc kEglProcs[] = {
    TESSERA_EGL_PROC(eglGetError),
    TESSERA_EGL_PROC(eglGetDisplay),
    TESSERA_EGL_PROC(eglGetPlatformDisplay),
    TESSERA_EGL_PROC(eglGetPlatformDisplayEXT),
    TESSERA_EGL_PROC(eglInitialize),
    TESSERA_EGL_PROC(eglTerminate),
    TESSERA_EGL_PROC(eglQueryString),
    TESSERA_EGL_PROC(eglGetConfigs),
    TESSERA_EGL_PROC(eglGetConfigAttrib),
    TESSERA_EGL_PROC(eglChooseConfig),
    TESSERA_EGL_PROC(eglCreateWindowSurface),
    TESSERA_EGL_PROC(eglCreatePlatformWindowSurface),
    TESSERA_EGL_PROC(eglCreatePlatformWindowSurfaceEXT),
    TESSERA_EGL_PROC(eglCreatePbufferSurface),
    TESSERA_EGL_PROC(eglCreatePixmapSurface),
    TESSERA_EGL_PROC(eglCreatePlatformPixmapSurface),
    TESSERA_EGL_PROC(eglCreatePlatformPixmapSurfaceEXT),
    TESSERA_EGL_PROC(eglDestroySurface),
    TESSERA_EGL_PROC(eglQuerySurface),
    TESSERA_EGL_PROC(eglSurfaceAttrib),
    TESSERA_EGL_PROC(eglBindAPI),
    TESSERA_EGL_PROC(eglQueryAPI),
    TESSERA_EGL_PROC(eglCreateContext),
    TESSERA_EGL_PROC(eglDestroyContext),
    TESSERA_EGL_PROC(eglMakeCurrent),
    TESSERA_EGL_PROC(eglGetCurrentContext),
    TESSERA_EGL_PROC(eglGetCurrentSurface),
    TESSERA_EGL_PROC(eglGetCurrentDisplay),
    TESSERA_EGL_PROC(eglQueryContext),
    TESSERA_EGL_PROC(eglSwapBuffers),
    TESSERA_EGL_PROC(eglSwapInterval),
    TESSERA_EGL_PROC(eglWaitClient),
    TESSERA_EGL_PROC(eglWaitGL),
    TESSERA_EGL_PROC(eglWaitNative),
    TESSERA_EGL_PROC(eglReleaseThread),
    TESSERA_EGL_PROC(eglBindTexImage),
    TESSERA_EGL_PROC(eglReleaseTexImage),
    TESSERA_EGL_PROC(eglCopyBuffers),
    TESSERA_EGL_PROC(eglCreateSync),
    TESSERA_EGL_PROC(eglDestroySync),
    TESSERA_EGL_PROC(eglClientWaitSync),
    TESSERA_EGL_PROC(eglWaitSync),
    TESSERA_EGL_PROC(eglGetSyncAttrib),
    TESSERA_EGL_PROC(eglCreateImage),
    TESSERA_EGL_PROC(eglDestroyImage),
    TESSERA_EGL_PROC(eglCreatePbufferFromClientBuffer),
    TESSERA_EGL_PROC(eglGetProcAddress),
};
#undef TESSERA_EGL_PROC

}  // namespace

TESSERA_EGL_EXPORT __eglMustCastToProperFunctionPointerType eglGetProcAddress(const char* name) {
  using Fn = __eglMustCastToProperFunctionPointerType;
  if (!name) return nullptr;
  if (!std::strncmp(name, "egl", 3)) {
    for (const EglProc& p : kEglProcs)
      if (!std::strcmp(p.name, name)) return reinterpret_cast<Fn>(p.fn);
    return nullptr;
  }
  return reinterpret_cast<Fn>(glx().GetProcAddressARB(reinterpret_cast<const GLubyte*>(name)));
}
