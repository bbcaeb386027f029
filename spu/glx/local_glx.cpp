#include "local_glx.h"

#include <X11/Xutil.h>

#include <cstdlib>

namespace tessera::glx {
namespace {

constexpr int kGLX_VENDOR = 1, kGLX_VERSION = 2, kGLX_EXTENSIONS = 3;

const char* glx_string(int name) {
  switch (name) {
    case kGLX_VENDOR:
      return "Tessera";
    case kGLX_VERSION:
      return "1.4";
    case kGLX_EXTENSIONS:
      return kExtensions;
  }
  return nullptr;
}

}  // namespace

void raise_error(Display* d, unsigned char minor, int glx_error, XID resource) {
  if (!d) return;
  int major = 0, event = 0, error = 0;
  if (!XQueryExtension(d, "GLX", &major, &event, &error)) major = event = error = 0;
  XErrorEvent ev{};
  ev.type = 0;  // X_Error
  ev.display = d;
  ev.resourceid = resource;
  ev.serial = NextRequest(d) - 1;
  ev.error_code = static_cast<unsigned char>(glx_error < 0 ? -glx_error : error + glx_error);
  ev.request_code = static_cast<unsigned char>(major);
  ev.minor_code = minor;
  // The handler in force: setting one returns the one before, which is put back.
  XErrorHandler handler = XSetErrorHandler(nullptr);
  XSetErrorHandler(handler);
  if (handler) handler(d, &ev);
}

void install_identity(DispatchTable& t) {
  // No instance state: every answer is a constant.
  t.glXQueryVersion = {[](void*, Display*, int* maj, int* min) -> Bool {
                         if (maj) *maj = 1;
                         if (min) *min = 4;
                         return True;
                       },
                       nullptr};
  t.glXQueryExtension = {[](void*, Display* d, int* e, int* v) -> Bool {
                           int major = 0, event = 0, error = 0;
                           // The X server's GLX numbers, so that the errors raised here
                           // read as GLX's; without GLX on the server, 0.
                           if (!d || !XQueryExtension(d, "GLX", &major, &event, &error))
                             event = error = 0;
                           if (e) *e = error;
                           if (v) *v = event;
                           return True;
                         },
                         nullptr};
  t.glXQueryExtensionsString = {[](void*, Display*, int) -> const char* { return kExtensions; },
                                nullptr};
  t.glXGetClientString = {[](void*, Display*, int n) -> const char* { return glx_string(n); },
                          nullptr};
  t.glXQueryServerString = {
      [](void*, Display*, int, int n) -> const char* { return glx_string(n); }, nullptr};
  t.glXIsDirect = {[](void*, Display*, GLXContext) -> Bool { return True; }, nullptr};
  t.glXSwapIntervalEXT = {[](void*, Display*, GLXDrawable, int) {}, nullptr};
  t.glXSwapIntervalMESA = {[](void*, unsigned int) -> int { return 0; }, nullptr};
  t.glXSwapIntervalSGI = {[](void*, int) -> int { return 0; }, nullptr};
}

XVisualInfo* default_visual(Display* d, int screen) {
  if (!d) return nullptr;
  XVisualInfo tmpl{};
  if (!XMatchVisualInfo(d, screen, DefaultDepth(d, screen), TrueColor, &tmpl)) return nullptr;
  auto* vi = static_cast<XVisualInfo*>(std::malloc(sizeof(XVisualInfo)));
  if (vi) *vi = tmpl;
  return vi;
}

}  // namespace tessera::glx
