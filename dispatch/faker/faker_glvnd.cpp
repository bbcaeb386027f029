// The faker as a glvnd vendor library. Debian's libGL, libGLX, libOpenGL and libEGL are
// glvnd's dispatchers: they hand GLX and EGL calls to a vendor library and GL calls to the
// functions that vendor names. build/lib/glvnd/libGLX_tessera.so.0 (picked with
// __GLX_VENDOR_LIBRARY_NAME=tessera) and libEGL_tessera.so.0 (named by the EGL vendor file
// build/lib/glvnd/egl_vendor.d/50_tessera.json, for __EGL_VENDOR_LIBRARY_FILENAMES) are this
// library under other names, so a program that LD_PRELOAD cannot reach (one that dlopens
// libGL by its full path, or whose libraries bind GL deep) still draws through the chain.
//
// Every function is the faker's own exported entry point, found by name in this library: the
// GL and GLX ones the generator made (faker_entrypoints.cpp), the EGL ones of faker_egl.cpp.
// glvnd wants a "dispatch function" for each GLX and EGL extension function, one that finds
// the vendor of its arguments; Tessera is then the only vendor of the process (glvnd loads
// just the one named), so the function itself is its own dispatch function, except where
// glvnd must learn of a new object: a context or pbuffer made by an extension function.
//
// This translation unit sees the system's GLX and EGL headers (glvnd's ABI is written in
// them) and none of Tessera's dispatch headers, which declare the registry's own types.

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glx.h>
#include <dlfcn.h>
#include <glvnd/libeglabi.h>
#include <glvnd/libglxabi.h>

#include <cstring>

namespace {

void* self_handle() {
  static void* h = [] {
    Dl_info info{};
    if (!dladdr(reinterpret_cast<const void*>(&self_handle), &info) || !info.dli_fname)
      return static_cast<void*>(nullptr);
    return dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD);
  }();
  return h;
}

void* own(const char* name) {
  void* h = self_handle();
  return h && name ? dlsym(h, name) : nullptr;
}

// ---- GLX ----

const __GLXapiExports* g_glx = nullptr;
__GLXvendorInfo* g_glx_vendor = nullptr;

using CreateContextAttribs = GLXContext (*)(Display*, GLXFBConfig, GLXContext, Bool, const int*);
using CreatePbufferSGIX = GLXPbufferSGIX (*)(Display*, GLXFBConfigSGIX, unsigned int, unsigned int,
                                             int*);

GLXContext create_context_attribs(Display* d, GLXFBConfig c, GLXContext share, Bool direct,
                                  const int* attribs) {
  static auto real = reinterpret_cast<CreateContextAttribs>(own("glXCreateContextAttribsARB"));
  GLXContext ctx = real ? real(d, c, share, direct, attribs) : nullptr;
  // libGLX finds a context's vendor when it is made current: it must know this one.
  if (ctx && g_glx->addVendorContextMapping(d, ctx, g_glx_vendor) != 0) return nullptr;
  return ctx;
}

GLXPbufferSGIX create_pbuffer_sgix(Display* d, GLXFBConfigSGIX c, unsigned int w, unsigned int h,
                                   int* attribs) {
  static auto real = reinterpret_cast<CreatePbufferSGIX>(own("glXCreateGLXPbufferSGIX"));
  GLXPbufferSGIX p = real ? real(d, c, w, h, attribs) : 0;
  if (p) g_glx->addVendorDrawableMapping(d, p, g_glx_vendor);
  return p;
}

void* glx_dispatch_address(const GLubyte* name) {
  const char* n = reinterpret_cast<const char*>(name);
  if (!n || std::strncmp(n, "glX", 3) != 0) return nullptr;  // GL: libGLX asks getProcAddress
  if (!std::strcmp(n, "glXCreateContextAttribsARB"))
    return reinterpret_cast<void*>(&create_context_attribs);
  if (!std::strcmp(n, "glXCreateGLXPbufferSGIX"))
    return reinterpret_cast<void*>(&create_pbuffer_sgix);
  return own(n);
}

// ---- EGL ----

using GetPlatformDisplay = EGLDisplay (*)(EGLenum, void*, const EGLAttrib*);
using GetDisplay = EGLDisplay (*)(EGLNativeDisplayType);

EGLDisplay egl_platform_display(EGLenum platform, void* native, const EGLAttrib* attribs) {
  // EGL_NONE: eglGetDisplay's call, whose platform libEGL could not tell; the faker's own
  // eglGetDisplay takes any native display for an X11 one, as Mesa's does by default.
  if (platform == EGL_NONE) {
    static auto get = reinterpret_cast<GetDisplay>(own("eglGetDisplay"));
    return get ? get(static_cast<EGLNativeDisplayType>(native)) : EGL_NO_DISPLAY;
  }
  static auto real = reinterpret_cast<GetPlatformDisplay>(own("eglGetPlatformDisplay"));
  return real ? real(platform, native, attribs) : EGL_NO_DISPLAY;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) Bool __glx_Main(uint32_t version,
                                                                  const __GLXapiExports* exports,
                                                                  __GLXvendorInfo* vendor,
                                                                  __GLXapiImports* imports) {
  if (GLX_VENDOR_ABI_GET_MAJOR_VERSION(version) != GLX_VENDOR_ABI_MAJOR_VERSION || !self_handle())
    return False;
  g_glx = exports;
  g_glx_vendor = vendor;
  // Every screen: the X server's own GLX is not what draws.
  imports->isScreenSupported = [](Display*, int) -> Bool { return True; };
  imports->getProcAddress = [](const GLubyte* name) -> void* {
    return own(reinterpret_cast<const char*>(name));
  };
  imports->getDispatchAddress = &glx_dispatch_address;
  // Indexes serve dispatch functions that look the vendor up; these never need to.
  imports->setDispatchIndex = [](const GLubyte*, int) {};
  return True;
}

extern "C" __attribute__((visibility("default"))) EGLBoolean __egl_Main(uint32_t version,
                                                                        const __EGLapiExports*,
                                                                        __EGLvendorInfo*,
                                                                        __EGLapiImports* imports) {
  if (EGL_VENDOR_ABI_GET_MAJOR_VERSION(version) != EGL_VENDOR_ABI_MAJOR_VERSION || !self_handle())
    return EGL_FALSE;
  imports->getPlatformDisplay = &egl_platform_display;
  imports->getSupportsAPI = [](EGLenum api) -> EGLBoolean {
    return api == EGL_OPENGL_API || api == EGL_OPENGL_ES_API;
  };
  imports->getVendorString = [](int name) -> const char* {
    // The platforms faker_egl.cpp serves (others get EGL_NO_DISPLAY from it).
    if (name == __EGL_VENDOR_STRING_PLATFORM_EXTENSIONS)
      return "EGL_EXT_platform_base EGL_KHR_platform_x11 EGL_EXT_platform_x11";
    return nullptr;
  };
  imports->getProcAddress = [](const char* name) -> void* { return own(name); };
  imports->getDispatchAddress = [](const char* name) -> void* {
    return name && !std::strncmp(name, "egl", 3) ? own(name) : nullptr;
  };
  imports->setDispatchIndex = [](const char*, int) {};
  return EGL_TRUE;
}
