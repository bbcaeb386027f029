#pragma once

// Pixel transfer for the pack SPU. The program's pixel-store state (GL_UNPACK_*, GL_PACK_*)
// and its pixel buffer bindings are kept here and never sent: images travel tightly packed
// with that state already applied (docs/wire-format.md, "Pixel transfer"), and the queries
// of it are answered here. Push/PopClientAttrib are tracked and still forwarded.

#include <vector>

#include "pack_functions.h"
#include "tessera/packer/pixels.h"

namespace tessera::pack {

class PixelState {
 public:
  pixels::PixelStore unpack, pack;
  GLuint unpack_buffer = 0, pack_buffer = 0;

  // Sets one pixel-store value; false for a pname or value this state does not take (the
  // call then goes to the server, which raises GL's error or knows the pname).
  bool store(GLenum pname, GLint value);
  // One of the values kept here, or false if pname is not one of them.
  bool query(GLenum pname, GLint* value) const;
  void push(GLbitfield mask);
  void pop();
  // glClientAttribDefaultEXT: the groups of `mask` back to GL's initial values.
  void defaults(GLbitfield mask);

 private:
  friend void install_pixel_commands(DispatchTable&, PackTarget*, PixelState*);
  struct Saved {
    GLbitfield mask;
    pixels::PixelStore unpack, pack;
    GLuint unpack_buffer, pack_buffer;
  };
  std::vector<Saved> stack_;
  PackTarget* target_ = nullptr;
  DispatchTable next_{};  // the slots as they were before these overrides
  bool reported_unknown_ = false;

  pixels::Source unpack_source(const void* p) const;
  pixels::Source pack_destination(void* p) const;
  void unknown(const char* command, GLenum format, GLenum type);
  void read_pixels(GLint x, GLint y, GLsizei w, GLsizei h, GLenum format, GLenum type, void* p);
  void get_polygon_stipple(GLubyte* mask);
  void get_tex_image(GLenum target, GLint level, GLenum format, GLenum type, void* p);
  void get_pixel_map(GLenum map, GLenum type, void* values);
  // glPixelMap*v with a pixel unpack buffer bound: the pointer is an offset into it (true).
  bool pixel_map_from_buffer(GLenum map, GLenum type, GLsizei size, const void* values);
};

// Overrides the pixel-transfer, pixel-store and pixel-buffer slots of `table`.
void install_pixel_commands(DispatchTable& table, PackTarget* target, PixelState* state);

}  // namespace tessera::pack
