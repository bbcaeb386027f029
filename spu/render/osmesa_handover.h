#pragma once

// Handing a window of the osmesa backend from one context to another.
//
// OSMesa 22.3 gives every context colour, depth and stencil storage of its own and copies
// the colour out into the bound buffer at glFlush/glFinish; a context bound to a buffer
// starts from its own storage, whatever the buffer holds (measured: a context bound to a
// buffer another context had cleared to red and depth 0.25 reads black and depth 0). GLX lets
// several contexts draw into one window, each seeing the others' pixels (piglit's
// glx-multi-context-single-window draws with eight contexts into one window, depth-tested
// against each other's quads). So the window's contents move between contexts:
// - save: the context that has them completes its drawing (the window's pixels then hold its
//   colour) and copies its depth and stencil out;
// - load: the context that takes the window gets those pixels, depth and stencil into its
//   own storage (textures blitted into framebuffer 0).
// The policy (who has the contents, when they move) is the backend's; this file only moves
// them, with every piece of the program's GL state it touches put back as it was.

#include <GL/gl.h>
#include <GL/glext.h>

#include <cstdint>
#include <mutex>
#include <vector>

namespace tessera::render {

// A window's depth and stencil as the last context that let go of it left them: GL's
// GL_UNSIGNED_INT_24_8 (depth and stencil) or GL_UNSIGNED_INT (depth only) values, bottom row
// first. Empty until saved.
struct SavedDepth {
  std::mutex mu;  // saved under the render SPU's lock, loaded from the program's thread
  std::vector<std::uint32_t> values;
  int width = 0, height = 0;
};

// The objects one context loads windows through, named from the backend's private range.
struct LoadObjects {
  GLuint fbo = 0, color = 0, depth = 0;
};

class WindowHandover {
 public:
  // `proc`: the backend's lookup of GL functions by name.
  explicit WindowHandover(void* (*proc)(void* self, const char* name), void* self);
  bool ok() const;

  // With the context current, bound to a `width`x`height` window of buffers `visual`
  // (VisualBit): completes its drawing into the window's pixels and saves depth and stencil.
  void save(unsigned visual, int width, int height, SavedDepth& out) const;
  // With the taking context current on the window: its framebuffer 0 gets `rgba` (the
  // window's pixels, bottom row first) and the saved depth and stencil, if they are the
  // window's size.
  void load(LoadObjects& objects, unsigned visual, int width, int height, const unsigned char* rgba,
            SavedDepth& depth) const;

 private:
  struct PixelStore;
  void reset_pixel_store(GLenum first, PixelStore& saved) const;
  void restore_pixel_store(GLenum first, const PixelStore& saved) const;

  void (*GetIntegerv)(GLenum, GLint*) = nullptr;
  GLboolean (*IsEnabled)(GLenum) = nullptr;
  void (*Enable)(GLenum) = nullptr;
  void (*Disable)(GLenum) = nullptr;
  void (*Finish)() = nullptr;
  void (*PixelStorei)(GLenum, GLint) = nullptr;
  void (*BindBuffer)(GLenum, GLuint) = nullptr;
  void (*ReadPixels)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*) = nullptr;
  void (*BindTexture)(GLenum, GLuint) = nullptr;
  void (*TexImage2D)(GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum,
                     const void*) = nullptr;
  void (*BindFramebuffer)(GLenum, GLuint) = nullptr;
  void (*FramebufferTexture2D)(GLenum, GLenum, GLenum, GLuint, GLint) = nullptr;
  void (*DrawBuffer)(GLenum) = nullptr;
  void (*ReadBuffer)(GLenum) = nullptr;
  void (*BlitFramebuffer)(GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield,
                          GLenum) = nullptr;
};

}  // namespace tessera::render
