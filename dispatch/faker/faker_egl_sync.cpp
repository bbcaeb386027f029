// The rest of EGL 1.5's core for the faker's EGL (faker_egl.cpp): fence syncs, and the image
// and client-buffer calls. glvnd's libEGL loads a vendor only when it has every core function
// (faker_glvnd.cpp), and a program may call any of them.
//
// A fence is signaled when it is made: eglCreateSync waits until the servers have carried out
// every command before it (glXWaitGL, a glFinish round trip), so every later wait is already
// satisfied. No image target and no client buffer type can be served (an EGLImage would have
// to name a server's object across the stream): those calls fail as EGL says they do for a
// target or type the implementation lacks.

#include <mutex>
#include <set>

#include "faker_egl.h"

namespace tessera::faker::egl {
namespace {

struct Sync {
  EGLDisplay dpy;
};

struct Syncs {
  std::mutex mu;
  std::set<const Sync*> live;
};

Syncs& syncs() {
  static Syncs* s = new Syncs;  // never destroyed: other threads may still call EGL at exit
  return *s;
}

// The sync behind a handle of display `d`, or nullptr (and the error EGL names).
const Sync* sync_of(EGLDisplay d, EGLSync s) {
  if (!display(d)) return nullptr;
  std::lock_guard lock(syncs().mu);
  auto* p = static_cast<const Sync*>(s);
  if (!syncs().live.count(p) || p->dpy != d)
    return fail_with<const Sync*>(EGL_BAD_PARAMETER, nullptr);
  return p;
}

}  // namespace
}  // namespace tessera::faker::egl

using namespace tessera::faker::egl;

TESSERA_EGL_EXPORT EGLSync eglCreateSync(EGLDisplay dpy, EGLenum type, const EGLAttrib* attribs) {
  if (!display(dpy)) return EGL_NO_SYNC;
  if (type != EGL_SYNC_FENCE) return fail_with(EGL_BAD_PARAMETER, EGL_NO_SYNC);
  if (attribs && attribs[0] != EGL_NONE) return fail_with(EGL_BAD_ATTRIBUTE, EGL_NO_SYNC);
  // A fence goes into the current context's command stream: there must be one.
  if (!t_cur.ctx) return fail_with(EGL_BAD_MATCH, EGL_NO_SYNC);
  glx().WaitGL();
  auto* s = new Sync{dpy};
  std::lock_guard lock(syncs().mu);
  syncs().live.insert(s);
  ok();
  return const_cast<Sync*>(s);
}

TESSERA_EGL_EXPORT EGLBoolean eglDestroySync(EGLDisplay dpy, EGLSync sync) {
  const Sync* s = sync_of(dpy, sync);
  if (!s) return EGL_FALSE;
  {
    std::lock_guard lock(syncs().mu);
    syncs().live.erase(s);
  }
  delete s;
  return ok();
}

TESSERA_EGL_EXPORT EGLint eglClientWaitSync(EGLDisplay dpy, EGLSync sync, EGLint, EGLTime) {
  if (!sync_of(dpy, sync)) return EGL_FALSE;
  ok();
  return EGL_CONDITION_SATISFIED;
}

TESSERA_EGL_EXPORT EGLBoolean eglWaitSync(EGLDisplay dpy, EGLSync sync, EGLint flags) {
  if (!sync_of(dpy, sync)) return EGL_FALSE;
  if (flags != 0) return fail(EGL_BAD_PARAMETER);
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglGetSyncAttrib(EGLDisplay dpy, EGLSync sync, EGLint attribute,
                                               EGLAttrib* value) {
  if (!sync_of(dpy, sync)) return EGL_FALSE;
  if (!value) return fail(EGL_BAD_PARAMETER);
  switch (attribute) {
    case EGL_SYNC_TYPE:
      *value = EGL_SYNC_FENCE;
      return ok();
    case EGL_SYNC_STATUS:
      *value = EGL_SIGNALED;
      return ok();
    case EGL_SYNC_CONDITION:
      *value = EGL_SYNC_PRIOR_COMMANDS_COMPLETE;
      return ok();
  }
  return fail(EGL_BAD_ATTRIBUTE);
}

TESSERA_EGL_EXPORT EGLImage eglCreateImage(EGLDisplay dpy, EGLContext, EGLenum, EGLClientBuffer,
                                           const EGLAttrib*) {
  if (!display(dpy)) return EGL_NO_IMAGE;
  return fail_with(EGL_BAD_PARAMETER, EGL_NO_IMAGE);
}

TESSERA_EGL_EXPORT EGLBoolean eglDestroyImage(EGLDisplay dpy, EGLImage) {
  if (!display(dpy)) return EGL_FALSE;
  return fail(EGL_BAD_PARAMETER);  // none was ever made
}

TESSERA_EGL_EXPORT EGLSurface eglCreatePbufferFromClientBuffer(EGLDisplay dpy, EGLenum,
                                                               EGLClientBuffer, EGLConfig,
                                                               const EGLint*) {
  if (!display(dpy)) return EGL_NO_SURFACE;
  return fail_with(EGL_BAD_PARAMETER, EGL_NO_SURFACE);
}
