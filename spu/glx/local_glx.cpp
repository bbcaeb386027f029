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

void install_identity(DispatchTable& t) {
  // No instance state: every answer is a constant.
  t.glXQueryVersion = {[](void*, Display*, int* maj, int* min) -> Bool {
                         if (maj) *maj = 1;
                         if (min) *min = 4;
                         return True;
                       },
                       nullptr};
  t.glXQueryExtension = {[](void*, Display*, int* e, int* v) -> Bool {
                           if (e) *e = 0;
                           if (v) *v = 0;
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
