#pragma once

// What the egl backend's files share about windows as client contexts see them: the names of
// the default framebuffer's buffers, a window's storage, one context's views of windows
// (egl_backend.cpp makes them, egl_framebuffer0.cpp translates framebuffer 0 to them).

#include <cstdint>
#include <unordered_map>

#include "egl_gl.h"
#include "egl_multisample.h"

namespace tessera::render::egl {

// Names of the backend's objects in client contexts count down from here.
constexpr GLuint kPrivateTop = 0xFFFFFFF0u, kPrivateBottom = 0xC0000000u;

// The default framebuffer's colour buffer names that select its one colour buffer.
inline bool names_window_color(GLenum buf) {
  switch (buf) {
    case kFRONT_LEFT:
    case kBACK_LEFT:
    case kFRONT:
    case kBACK:
    case kLEFT:
    case kFRONT_AND_BACK:
      return true;
  }
  return false;
}
inline bool names_front(GLenum buf) {
  return buf == kFRONT || buf == kFRONT_LEFT;
}
// What a draw/read buffer of the default framebuffer is on the window's FBO (`front`: the
// window has a front buffer of its own). Names that are wrong for the default framebuffer stay
// as they are, so GL reports them as it would.
inline GLenum color_buffer(GLenum buf, bool front) {
  if (!names_window_color(buf)) return buf;
  return front && names_front(buf) ? kCOLOR_ATTACHMENT1 : kCOLOR_ATTACHMENT0;
}
// For reading, GL_LEFT is the front left buffer.
inline GLenum read_color_buffer(GLenum buf, bool front) {
  if (front && buf == kLEFT) return kCOLOR_ATTACHMENT1;
  return color_buffer(buf, front);
}
// glInvalidate*/glGet*AttachmentParameter names of the default framebuffer's parts.
inline GLenum attachment(GLenum a, bool front) {
  if (a == kCOLOR) return kCOLOR_ATTACHMENT0;
  if (names_window_color(a)) return color_buffer(a, front);
  if (a == kDEPTH) return kDEPTH_ATTACHMENT;
  if (a == kSTENCIL) return kSTENCIL_ATTACHMENT;
  return a;
}

// One size of a window's storage, made in the root context.
struct Store {
  GLuint fbo = 0, color = 0, front = 0, depth = 0;  // root context names; front 0: none
  EGLImageKHR color_image = EGL_NO_IMAGE_KHR, front_image = EGL_NO_IMAGE_KHR,
              depth_image = EGL_NO_IMAGE_KHR;
};

// A window as one client context sees it: its FBO and the imported images.
struct View {
  GLuint fbo = 0, color = 0, front = 0, depth = 0;  // names in the client context, kPrivateTop down
  std::uint64_t generation = ~std::uint64_t{0};
  GLenum draw_buffer = kBACK, read_buffer = kBACK;  // what the program selected
  bool has_depth = false, has_stencil = false, has_front = false;
  int samples = 0;  // a multisample window's: then `fbo` has ms's renderbuffers
  MultisampleView ms;
};

// One client context's views of windows, and what framebuffer 0 means in it now (only
// touched by the thread that has the context current).
struct ContextViews {
  std::unordered_map<std::uint64_t, View> views;  // by window serial
  GLuint draw_fbo = 0, read_fbo = 0;
  std::uint64_t draw_serial = 0, read_serial = 0;

  // The view whose FBO is `fbo`, or nullptr (for 0 and the program's own FBOs).
  View* view_of(GLint fbo) {
    if (fbo == 0) return nullptr;
    for (auto& [serial, v] : views)
      if (v.fbo == static_cast<GLuint>(fbo)) return &v;
    return nullptr;
  }
};

}  // namespace tessera::render::egl
