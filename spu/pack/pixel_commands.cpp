#include "pixel_commands.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "tessera/log.h"
#include "tessera/packer/generated.h"

namespace tessera::pack {
namespace {

using pixels::PixelStore;

// GL_MAX_CLIENT_ATTRIB_STACK_DEPTH is at least 16; Mesa's is 16. A deeper push is GL's
// overflow error, raised by the server, and saves nothing here either.
constexpr std::size_t kMaxClientAttribDepth = 16;

PixelState* self(void* s) {
  return static_cast<PixelState*>(s);
}

GLint* field(PixelStore& s, GLenum pname, bool* is_bool) {
  using namespace pixels;
  *is_bool = false;
  switch (pname) {
    case kUnpackAlignment:
    case kPackAlignment:
      return &s.alignment;
    case kUnpackRowLength:
    case kPackRowLength:
      return &s.row_length;
    case kUnpackImageHeight:
    case kPackImageHeight:
      return &s.image_height;
    case kUnpackSkipPixels:
    case kPackSkipPixels:
      return &s.skip_pixels;
    case kUnpackSkipRows:
    case kPackSkipRows:
      return &s.skip_rows;
    case kUnpackSkipImages:
    case kPackSkipImages:
      return &s.skip_images;
    case kUnpackSwapBytes:
    case kPackSwapBytes:
      *is_bool = true;
      return &s.swap_bytes;
    case kUnpackLsbFirst:
    case kPackLsbFirst:
      *is_bool = true;
      return &s.lsb_first;
  }
  return nullptr;
}

bool is_unpack(GLenum pname) {
  return (pname >= 0x0CF0 && pname <= 0x0CF5) || pname == pixels::kUnpackSkipImages ||
         pname == pixels::kUnpackImageHeight;
}

std::string hex(GLenum v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X", v);
  return b;
}

}  // namespace

bool PixelState::store(GLenum pname, GLint value) {
  bool is_bool = false;
  GLint* f = field(is_unpack(pname) ? unpack : pack, pname, &is_bool);
  if (!f) return false;
  if (is_bool) {
    *f = value != 0;
    return true;
  }
  if (pname == pixels::kUnpackAlignment || pname == pixels::kPackAlignment) {
    if (value != 1 && value != 2 && value != 4 && value != 8) return false;
  } else if (value < 0) {
    return false;
  }
  *f = value;
  return true;
}

bool PixelState::query(GLenum pname, GLint* value) const {
  if (pname == pixels::kPixelUnpackBufferBinding) {
    *value = static_cast<GLint>(unpack_buffer);
    return true;
  }
  if (pname == pixels::kPixelPackBufferBinding) {
    *value = static_cast<GLint>(pack_buffer);
    return true;
  }
  bool is_bool = false;
  PixelStore copy = is_unpack(pname) ? unpack : pack;
  const GLint* f = field(copy, pname, &is_bool);
  if (!f) return false;
  *value = *f;
  return true;
}

void PixelState::push(GLbitfield mask) {
  if (stack_.size() >= kMaxClientAttribDepth) return;
  stack_.push_back({mask, unpack, pack, unpack_buffer, pack_buffer});
}

void PixelState::pop() {
  if (stack_.empty()) return;
  const Saved& s = stack_.back();
  if (s.mask & pixels::kClientPixelStoreBit) {
    unpack = s.unpack;
    pack = s.pack;
    unpack_buffer = s.unpack_buffer;
    pack_buffer = s.pack_buffer;
  }
  stack_.pop_back();
}

void PixelState::defaults(GLbitfield mask) {
  if (!(mask & pixels::kClientPixelStoreBit)) return;
  unpack = pixels::PixelStore{};
  pack = pixels::PixelStore{};
  unpack_buffer = 0;
  pack_buffer = 0;
}

pixels::Source PixelState::unpack_source(const void* p) const {
  pixels::Source s;
  s.store = &unpack;
  if (unpack_buffer) {
    s.buffer = true;
    s.offset = static_cast<std::uint64_t>(reinterpret_cast<std::uintptr_t>(p));
  } else {
    s.data = p;
  }
  return s;
}

pixels::Source PixelState::pack_destination(void* p) const {
  pixels::Source s;
  s.store = &pack;
  if (pack_buffer) {
    s.buffer = true;
    s.offset = static_cast<std::uint64_t>(reinterpret_cast<std::uintptr_t>(p));
  }
  return s;
}

void PixelState::unknown(const char* command, GLenum format, GLenum type) {
  if (reported_unknown_) return;
  reported_unknown_ = true;
  log_warn(std::string("pack: ") + command + ": pixel format " + hex(format) + " with type " +
           hex(type) + " is not known here; the call goes without its pixels (reported once)");
}

void PixelState::read_pixels(GLint x, GLint y, GLsizei w, GLsizei h, GLenum format, GLenum type,
                             void* p) {
  packer::Packer& pk = target_->packer();
  if (pack_buffer) {
    // Into a buffer on the server: nothing comes back, so nothing is waited for.
    pixels::pack_glReadPixels(pk, 0, pack_destination(p), x, y, w, h, format, type);
    return;
  }
  std::optional<pixels::PixelGroup> g = pixels::pixel_group(format, type);
  std::optional<std::uint64_t> tight = pixels::tight_bytes(format, type, w, h, 1);
  if (tight && *tight >= codec::kTooBig) {
    log_error("pack: glReadPixels of " + std::to_string(w) + "x" + std::to_string(h) +
              " is larger than the " + std::to_string(codec::kMaxArrayBytes) +
              "-byte limit; nothing was read");
    return;
  }
  if (!g) unknown("glReadPixels", format, type);
  const std::uint64_t id = target_->next_request_id();
  pixels::pack_glReadPixels(pk, id, pack_destination(nullptr), x, y, w, h, format, type);
  ReplyReader rr = target_->round_trip(id, "glReadPixels");
  if (!g || !p) return;
  std::vector<unsigned char> image(*tight);
  rr.output(image.data(), image.size());
  if (rr.ok()) pixels::scatter(*g, pack, w, h, 1, 2, image.data(), p);
}

void PixelState::get_tex_image(GLenum target, GLint level, GLenum format, GLenum type, void* p) {
  packer::Packer& pk = target_->packer();
  if (pack_buffer) {
    pixels::pack_glGetTexImage(pk, 0, pack_destination(p), target, level, format, type);
    return;
  }
  std::optional<pixels::PixelGroup> g = pixels::pixel_group(format, type);
  if (!g) unknown("glGetTexImage", format, type);
  const std::uint64_t id = target_->next_request_id();
  pixels::pack_glGetTexImage(pk, id, pack_destination(nullptr), target, level, format, type);
  ReplyReader rr = target_->round_trip(id, "glGetTexImage");
  GLint w = 0, h = 0, d = 0;
  rr.result(w);
  rr.result(h);
  rr.result(d);
  bool layered3 = target == 0x806F || target == 0x8C1A || target == 0x8513 || target == 0x9009;
  std::optional<std::uint64_t> tight =
      pixels::tight_bytes(format, type, w, h, layered3 ? std::max(d, 1) : 1);
  if (!g || !p || !tight || w <= 0 || h <= 0) return;
  std::vector<unsigned char> image(*tight);
  rr.output(image.data(), image.size());
  // 3D images (and the layers of arrays and cube maps) take the pack state's image height
  // and skipped images; the others do not.
  bool layered = target == 0x806F || target == 0x8C1A || target == 0x8513 || target == 0x9009;
  if (rr.ok())
    pixels::scatter(*g, pack, w, h, layered ? std::max(d, 1) : 1, layered ? 3 : 2, image.data(), p);
}

void PixelState::get_polygon_stipple(GLubyte* mask) {
  packer::Packer& pk = target_->packer();
  if (pack_buffer) {
    pixels::pack_glGetPolygonStipple(pk, 0, pack_destination(mask));
    return;
  }
  const std::uint64_t id = target_->next_request_id();
  pixels::pack_glGetPolygonStipple(pk, id, pack_destination(nullptr));
  ReplyReader rr = target_->round_trip(id, "glGetPolygonStipple");
  unsigned char image[32 * 32 / 8] = {};
  rr.output(image, sizeof image);
  const pixels::PixelGroup bitmap{0, 1, true};
  if (rr.ok() && mask) pixels::scatter(bitmap, pack, 32, 32, 1, 2, image, mask);
}

void install_pixel_commands(DispatchTable& t, PackTarget* target, PixelState* st) {
  st->target_ = target;
  st->next_ = t;
  // Pixel-store state stays here: the server keeps tight values (see pixel_decoders.cpp).
  t.glPixelStorei = {[](void* s, GLenum pname, GLint v) {
                       if (!self(s)->store(pname, v)) self(s)->next_.glPixelStorei(pname, v);
                     },
                     st};
  t.glPixelStoref = {[](void* s, GLenum pname, GLfloat v) {
                       bool is_bool = false;
                       PixelStore scratch;
                       if (field(scratch, pname, &is_bool)) {
                         // As GL converts: booleans by != 0, integers rounded to nearest.
                         GLint i = is_bool ? (v != 0.0f) : static_cast<GLint>(std::lround(v));
                         if (self(s)->store(pname, i)) return;
                       }
                       self(s)->next_.glPixelStoref(pname, v);
                     },
                     st};
  t.glPushClientAttrib = {[](void* s, GLbitfield mask) {
                            self(s)->push(mask);
                            self(s)->next_.glPushClientAttrib(mask);
                          },
                          st};
  t.glPopClientAttrib = {[](void* s) {
                           self(s)->pop();
                           self(s)->next_.glPopClientAttrib();
                         },
                         st};
  // EXT_direct_state_access: a push that then resets, and the reset alone.
  t.glPushClientAttribDefaultEXT = {[](void* s, GLbitfield mask) {
                                      self(s)->push(mask);
                                      self(s)->defaults(mask);
                                      self(s)->next_.glPushClientAttribDefaultEXT(mask);
                                    },
                                    st};
  t.glClientAttribDefaultEXT = {[](void* s, GLbitfield mask) {
                                  self(s)->defaults(mask);
                                  self(s)->next_.glClientAttribDefaultEXT(mask);
                                },
                                st};
  t.glGetIntegerv = {[](void* s, GLenum pname, GLint* out) {
                       GLint v = 0;
                       if (!self(s)->query(pname, &v))
                         return self(s)->next_.glGetIntegerv(pname, out);
                       if (out) *out = v;
                     },
                     st};
  t.glGetBooleanv = {[](void* s, GLenum pname, GLboolean* out) {
                       GLint v = 0;
                       if (!self(s)->query(pname, &v))
                         return self(s)->next_.glGetBooleanv(pname, out);
                       if (out) *out = v != 0;
                     },
                     st};
  t.glGetFloatv = {[](void* s, GLenum pname, GLfloat* out) {
                     GLint v = 0;
                     if (!self(s)->query(pname, &v)) return self(s)->next_.glGetFloatv(pname, out);
                     if (out) *out = static_cast<GLfloat>(v);
                   },
                   st};
  t.glGetDoublev = {[](void* s, GLenum pname, GLdouble* out) {
                      GLint v = 0;
                      if (!self(s)->query(pname, &v))
                        return self(s)->next_.glGetDoublev(pname, out);
                      if (out) *out = v;
                    },
                    st};
  // Buffer bindings decide whether a pixel pointer is an offset; the bind still goes out.
  t.glBindBuffer = {[](void* s, GLenum target, GLuint buffer) {
                      if (target == pixels::kPixelUnpackBuffer) self(s)->unpack_buffer = buffer;
                      if (target == pixels::kPixelPackBuffer) self(s)->pack_buffer = buffer;
                      self(s)->next_.glBindBuffer(target, buffer);
                    },
                    st};
  t.glBindBufferARB = {[](void* s, GLenum target, GLuint buffer) {
                         if (target == pixels::kPixelUnpackBuffer) self(s)->unpack_buffer = buffer;
                         if (target == pixels::kPixelPackBuffer) self(s)->pack_buffer = buffer;
                         self(s)->next_.glBindBufferARB(target, buffer);
                       },
                       st};
  // Deleting a bound buffer unbinds it (GL 2.1 section 2.9).
  t.glDeleteBuffers = {[](void* s, GLsizei n, const GLuint* names) {
                         for (GLsizei i = 0; names && i < n; ++i) {
                           if (names[i] && names[i] == self(s)->unpack_buffer)
                             self(s)->unpack_buffer = 0;
                           if (names[i] && names[i] == self(s)->pack_buffer)
                             self(s)->pack_buffer = 0;
                         }
                         self(s)->next_.glDeleteBuffers(n, names);
                       },
                       st};
  t.glDeleteBuffersARB = {[](void* s, GLsizei n, const GLuint* names) {
                            for (GLsizei i = 0; names && i < n; ++i) {
                              if (names[i] && names[i] == self(s)->unpack_buffer)
                                self(s)->unpack_buffer = 0;
                              if (names[i] && names[i] == self(s)->pack_buffer)
                                self(s)->pack_buffer = 0;
                            }
                            self(s)->next_.glDeleteBuffersARB(n, names);
                          },
                          st};

  t.glTexImage1D = {[](void* s, GLenum target, GLint level, GLint ifmt, GLsizei w, GLint border,
                       GLenum format, GLenum type, const void* p) {
                      PixelState& ps = *self(s);
                      if (!pixels::pack_glTexImage1D(ps.target_->packer(), ps.unpack_source(p),
                                                     target, level, ifmt, w, border, format, type))
                        ps.unknown("glTexImage1D", format, type);
                    },
                    st};
  t.glTexImage2D = {
      [](void* s, GLenum target, GLint level, GLint ifmt, GLsizei w, GLsizei h, GLint border,
         GLenum format, GLenum type, const void* p) {
        PixelState& ps = *self(s);
        if (!pixels::pack_glTexImage2D(ps.target_->packer(), ps.unpack_source(p), target, level,
                                       ifmt, w, h, border, format, type))
          ps.unknown("glTexImage2D", format, type);
      },
      st};
  t.glTexImage3D = {
      [](void* s, GLenum target, GLint level, GLint ifmt, GLsizei w, GLsizei h, GLsizei d,
         GLint border, GLenum format, GLenum type, const void* p) {
        PixelState& ps = *self(s);
        if (!pixels::pack_glTexImage3D(ps.target_->packer(), ps.unpack_source(p), target, level,
                                       ifmt, w, h, d, border, format, type))
          ps.unknown("glTexImage3D", format, type);
      },
      st};
  t.glTexSubImage1D = {
      [](void* s, GLenum target, GLint level, GLint x, GLsizei w, GLenum format, GLenum type,
         const void* p) {
        PixelState& ps = *self(s);
        if (!pixels::pack_glTexSubImage1D(ps.target_->packer(), ps.unpack_source(p), target, level,
                                          x, w, format, type))
          ps.unknown("glTexSubImage1D", format, type);
      },
      st};
  t.glTexSubImage2D = {
      [](void* s, GLenum target, GLint level, GLint x, GLint y, GLsizei w, GLsizei h, GLenum format,
         GLenum type, const void* p) {
        PixelState& ps = *self(s);
        if (!pixels::pack_glTexSubImage2D(ps.target_->packer(), ps.unpack_source(p), target, level,
                                          x, y, w, h, format, type))
          ps.unknown("glTexSubImage2D", format, type);
      },
      st};
  t.glTexSubImage3D = {
      [](void* s, GLenum target, GLint level, GLint x, GLint y, GLint z, GLsizei w, GLsizei h,
         GLsizei d, GLenum format, GLenum type, const void* p) {
        PixelState& ps = *self(s);
        if (!pixels::pack_glTexSubImage3D(ps.target_->packer(), ps.unpack_source(p), target, level,
                                          x, y, z, w, h, d, format, type))
          ps.unknown("glTexSubImage3D", format, type);
      },
      st};
  t.glDrawPixels = {[](void* s, GLsizei w, GLsizei h, GLenum format, GLenum type, const void* p) {
                      PixelState& ps = *self(s);
                      if (!pixels::pack_glDrawPixels(ps.target_->packer(), ps.unpack_source(p), w,
                                                     h, format, type))
                        ps.unknown("glDrawPixels", format, type);
                    },
                    st};
  t.glBitmap = {[](void* s, GLsizei w, GLsizei h, GLfloat xo, GLfloat yo, GLfloat xm, GLfloat ym,
                   const GLubyte* p) {
                  PixelState& ps = *self(s);
                  pixels::pack_glBitmap(ps.target_->packer(), ps.unpack_source(p), w, h, xo, yo, xm,
                                        ym);
                },
                st};
  t.glPolygonStipple = {[](void* s, const GLubyte* p) {
                          PixelState& ps = *self(s);
                          pixels::pack_glPolygonStipple(ps.target_->packer(), ps.unpack_source(p));
                        },
                        st};
  t.glReadPixels = {[](void* s, GLint x, GLint y, GLsizei w, GLsizei h, GLenum format, GLenum type,
                       void* p) { self(s)->read_pixels(x, y, w, h, format, type, p); },
                    st};
  t.glGetPolygonStipple = {[](void* s, GLubyte* mask) { self(s)->get_polygon_stipple(mask); }, st};
  t.glGetTexImage = {[](void* s, GLenum target, GLint level, GLenum format, GLenum type, void* p) {
                       self(s)->get_tex_image(target, level, format, type, p);
                     },
                     st};
  // Pixel maps (overlay.toml, crGetPixelMapValues): a map's size is its own, and a bound
  // pixel buffer makes the pointer an offset.
  t.glGetPixelMapfv = {
      [](void* s, GLenum map, GLfloat* v) { self(s)->get_pixel_map(map, 0x1406, v); }, st};
  t.glGetPixelMapuiv = {
      [](void* s, GLenum map, GLuint* v) { self(s)->get_pixel_map(map, 0x1405, v); }, st};
  t.glGetPixelMapusv = {
      [](void* s, GLenum map, GLushort* v) { self(s)->get_pixel_map(map, 0x1403, v); }, st};
  t.glPixelMapfv = {[](void* s, GLenum map, GLsizei n, const GLfloat* v) {
                      if (!self(s)->pixel_map_from_buffer(map, 0x1406, n, v))
                        self(s)->next_.glPixelMapfv(map, n, v);
                    },
                    st};
  t.glPixelMapuiv = {[](void* s, GLenum map, GLsizei n, const GLuint* v) {
                       if (!self(s)->pixel_map_from_buffer(map, 0x1405, n, v))
                         self(s)->next_.glPixelMapuiv(map, n, v);
                     },
                     st};
  t.glPixelMapusv = {[](void* s, GLenum map, GLsizei n, const GLushort* v) {
                       if (!self(s)->pixel_map_from_buffer(map, 0x1403, n, v))
                         self(s)->next_.glPixelMapusv(map, n, v);
                     },
                     st};
}

void PixelState::get_pixel_map(GLenum map, GLenum type, void* values) {
  if (pack_buffer) {
    packer::pack_crGetPixelMapOffset(target_->packer(), map, type,
                                     reinterpret_cast<GLintptr>(values));
    return;
  }
  // GL_PIXEL_MAP_I_TO_I ... GL_PIXEL_MAP_A_TO_A and their sizes; another map is GL's error,
  // which the server raises for a count of 0.
  GLint size = 0;
  if (map >= 0x0C70 && map <= 0x0C79) next_.glGetIntegerv(map + (0x0CB0 - 0x0C70), &size);
  if (size < 0 || size > (1 << 16)) size = 0;
  std::vector<GLuint> words(std::size_t(size) + 1, 0);
  next_.crGetPixelMapValues(map, type, size, words.data());
  if (values && size > 0)
    std::memcpy(values, words.data(), std::size_t(size) * (type == 0x1403 ? 2 : 4));
}

bool PixelState::pixel_map_from_buffer(GLenum map, GLenum type, GLsizei size, const void* values) {
  if (!unpack_buffer) return false;
  packer::pack_crPixelMapOffset(target_->packer(), map, type, size,
                                reinterpret_cast<GLintptr>(values));
  return true;
}

}  // namespace tessera::pack
