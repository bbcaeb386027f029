#pragma once

// What the faker's EGL shares between its files (faker_egl.cpp: displays, surfaces,
// contexts; faker_egl_configs.cpp: configs): the faker's own GLX entry points it is built
// on, a display's record and the calling thread's EGL state.

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <X11/Xlib.h>

#include <utility>
#include <vector>

#include "faker_state.h"

#define TESSERA_EGL_EXPORT extern "C" __attribute__((visibility("default")))

namespace tessera::faker::egl {

// The faker's own GLX entry points (faker_entrypoints.cpp), in the registry's types (the
// system's GL/glx.h would declare those types a second time), looked up in the faker itself:
// a program may define GLX functions of its own (xscreensaver 6 implements glXSwapBuffers
// on EGL), and the dynamic linker binds a call by name to the program's first.
struct OwnGlx {
  GLXFBConfig* (*GetFBConfigs)(Display*, int, int*);
  int (*GetFBConfigAttrib)(Display*, GLXFBConfig, int, int*);
  const char* (*QueryExtensionsString)(Display*, int);
  GLXContext (*CreateContextAttribsARB)(Display*, GLXFBConfig, GLXContext, Bool, const int*);
  void (*DestroyContext)(Display*, GLXContext);
  Bool (*MakeContextCurrent)(Display*, GLXDrawable, GLXDrawable, GLXContext);
  void (*SwapBuffers)(Display*, GLXDrawable);
  void (*WaitGL)(void);
  __GLXextFuncPtr (*GetProcAddressARB)(const GLubyte*);
  GLXPbuffer (*CreatePbuffer)(Display*, GLXFBConfig, const int*);
  void (*DestroyPbuffer)(Display*, GLXPbuffer);
  GLXPixmap (*CreatePixmap)(Display*, GLXFBConfig, Pixmap, const int*);
  void (*DestroyPixmap)(Display*, GLXPixmap);
  void (*QueryDrawable)(Display*, GLXDrawable, int, unsigned int*);
};

const OwnGlx& glx();

constexpr int GLX_BUFFER_SIZE = 2, GLX_DOUBLEBUFFER = 5, GLX_RED_SIZE = 8, GLX_GREEN_SIZE = 9,
              GLX_BLUE_SIZE = 10, GLX_ALPHA_SIZE = 11, GLX_DEPTH_SIZE = 12, GLX_STENCIL_SIZE = 13,
              GLX_VISUAL_ID = 0x800B, GLX_DRAWABLE_TYPE = 0x8010, GLX_RENDER_TYPE = 0x8011,
              GLX_WINDOW_BIT = 1, GLX_PIXMAP_BIT = 2, GLX_PBUFFER_BIT = 4, GLX_RGBA_BIT = 1,
              GLX_SAMPLE_BUFFERS = 100000, GLX_SAMPLES = 100001, GLX_WIDTH = 0x801D,
              GLX_HEIGHT = 0x801E, GLX_LARGEST_PBUFFER = 0x801C, GLX_PBUFFER_HEIGHT = 0x8040,
              GLX_PBUFFER_WIDTH = 0x8041;
// A pbuffer's largest side (spu/pack/fb_configs.h, kMaxPbufferSide).
constexpr EGLint kMaxPbufferSide = 16384;

// An EGL display: the program's X display, and the configs eglInitialize found.
struct Dpy {
  Display* x = nullptr;
  bool initialized = false;
  bool es = false;  // the chain's GLX makes OpenGL ES contexts
  std::vector<GLXFBConfig> configs;
};

struct Surf;
struct Ctx;

struct Current {
  EGLint error = EGL_SUCCESS;
  EGLenum api = EGL_OPENGL_ES_API;  // EGL's default
  Ctx* ctx = nullptr;
  Surf* draw = nullptr;
  Surf* read = nullptr;
};
extern thread_local Current t_cur;

inline EGLBoolean fail(EGLint error) {
  t_cur.error = error;
  return EGL_FALSE;
}
template <class T>
T fail_with(EGLint error, T none) {
  t_cur.error = error;
  return none;
}
inline EGLBoolean ok() {
  t_cur.error = EGL_SUCCESS;
  return EGL_TRUE;
}

// The display behind a handle, or nullptr (and EGL_BAD_DISPLAY, or EGL_NOT_INITIALIZED
// when `initialized` asks for an initialized one).
Dpy* display(EGLDisplay d, bool initialized = true);
// A config handle is its index + 1 (also its EGL_CONFIG_ID); -1 for none of `d`'s.
int config_index(const Dpy& d, EGLConfig c);
EGLConfig config_handle(int index);

// An EGL_NONE-terminated attribute list (EGLint or EGLAttrib) as pairs.
template <class A>
std::vector<std::pair<EGLint, EGLint>> pairs(const A* list) {
  std::vector<std::pair<EGLint, EGLint>> out;
  for (; list && list[0] != EGL_NONE; list += 2) out.emplace_back(EGLint(list[0]), EGLint(list[1]));
  return out;
}

}  // namespace tessera::faker::egl

// EGL 1.5's fence syncs, images and client-buffer pbuffers (faker_egl_sync.cpp), for
// eglGetProcAddress's table in faker_egl.cpp.
TESSERA_EGL_EXPORT EGLSync eglCreateSync(EGLDisplay dpy, EGLenum type, const EGLAttrib* attribs);
TESSERA_EGL_EXPORT EGLBoolean eglDestroySync(EGLDisplay dpy, EGLSync sync);
TESSERA_EGL_EXPORT EGLint eglClientWaitSync(EGLDisplay dpy, EGLSync sync, EGLint flags,
                                            EGLTime timeout);
TESSERA_EGL_EXPORT EGLBoolean eglWaitSync(EGLDisplay dpy, EGLSync sync, EGLint flags);
TESSERA_EGL_EXPORT EGLBoolean eglGetSyncAttrib(EGLDisplay dpy, EGLSync sync, EGLint attribute,
                                               EGLAttrib* value);
TESSERA_EGL_EXPORT EGLImage eglCreateImage(EGLDisplay dpy, EGLContext ctx, EGLenum target,
                                           EGLClientBuffer buffer, const EGLAttrib* attribs);
TESSERA_EGL_EXPORT EGLBoolean eglDestroyImage(EGLDisplay dpy, EGLImage image);
TESSERA_EGL_EXPORT EGLSurface eglCreatePbufferFromClientBuffer(EGLDisplay dpy, EGLenum buftype,
                                                               EGLClientBuffer buffer,
                                                               EGLConfig config,
                                                               const EGLint* attribs);
