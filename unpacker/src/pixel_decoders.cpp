// Decoders of the pixel-transfer commands. Client images arrive tightly packed, so the
// server's pixel-store state is set to tight values before every call; images in a pixel
// buffer object arrive as an offset with the client's store state, which is applied for that
// one call and then put back to tight.

#include "tessera/unpacker/pixel_decoders.h"

#include "tessera/packer/pixels.h"

namespace tessera::unpacker {
namespace {

using pixels::PixelStore;

struct Image {
  const void* ptr = nullptr;
  bool buffer = false;
  bool sized = false;  // the format/type is known: ptr holds exactly the tight image
  PixelStore store = pixels::kTight;
};

bool read_store(Reader& r, PixelStore& s) {
  for (GLint* v : {&s.alignment, &s.row_length, &s.image_height, &s.skip_pixels, &s.skip_rows,
                   &s.skip_images, &s.swap_bytes, &s.lsb_first})
    if (!r.get(*v)) return false;
  return true;
}

// The pixel operand of an unpack command of format/type and extents w, h, d.
bool read_image(Reader& r, GLenum format, GLenum type, GLsizei w, GLsizei h, GLsizei d, int dims,
                Image& img) {
  std::uint32_t source = 0;
  if (!r.get(source)) return false;
  if (source == pixels::kSourceBuffer) {
    std::uint64_t offset = 0;
    if (!r.get(offset) || !read_store(r, img.store)) return false;
    img.buffer = true;
    img.sized = true;
    // GL checks an access through a buffer object against the buffer's size itself.
    img.ptr = reinterpret_cast<const void*>(static_cast<std::uintptr_t>(offset));
    return true;
  }
  if (source != pixels::kSourceClient)
    return r.fail("unknown pixel source " + std::to_string(source));
  std::optional<pixels::PixelGroup> g = pixels::pixel_group(format, type);
  // An unknown format/type cannot be sized, so only a NULL image is accepted with it.
  std::uint64_t expected =
      g ? pixels::layout(*g, pixels::kTight, w, h, d, dims).extent : codec::kTooBig;
  if (!r.array(img.ptr, expected, "pixels")) return false;
  img.sized = g.has_value();
  return true;
}

bool es_context(Reader& r, const DispatchTable& t) {
  StreamErrors* e = r.stream_errors();
  if (e && e->es_context >= 0) return e->es_context == 1;
  const bool es = is_es_version(reinterpret_cast<const char*>(t.glGetString(0x1F02 /* VERSION */)));
  if (e) e->es_context = es ? 1 : 0;
  return es;
}

// `es`: the context has no swap-bytes and LSB-first store (setting them is its GL error);
// the program cannot have set them there either, so they are 0 and left alone.
void set_store(const DispatchTable& t, bool pack, const PixelStore& s, bool es) {
  using namespace pixels;
  const GLenum* names;
  static constexpr GLenum kUnpack[] = {kUnpackAlignment,  kUnpackRowLength, kUnpackImageHeight,
                                       kUnpackSkipPixels, kUnpackSkipRows,  kUnpackSkipImages,
                                       kUnpackSwapBytes,  kUnpackLsbFirst};
  static constexpr GLenum kPack[] = {kPackAlignment,  kPackRowLength, kPackImageHeight,
                                     kPackSkipPixels, kPackSkipRows,  kPackSkipImages,
                                     kPackSwapBytes,  kPackLsbFirst};
  names = pack ? kPack : kUnpack;
  const GLint values[] = {s.alignment, s.row_length,  s.image_height, s.skip_pixels,
                          s.skip_rows, s.skip_images, s.swap_bytes,   s.lsb_first};
  for (int i = 0; i < (es ? 6 : 8); ++i) t.glPixelStorei(names[i], values[i]);
}

// Calls `call(ptr)` with the store and buffer binding the image needs. A client image must
// not be read through a buffer the server happens to have bound (its pointer would be taken
// as an offset), and an offset must never be used as a pointer when no buffer is bound.
template <class F>
bool with_image(Reader& r, const DispatchTable& t, bool pack, const Image& img, F&& call) {
  const GLenum binding = pack ? pixels::kPixelPackBufferBinding : pixels::kPixelUnpackBufferBinding;
  const GLenum target = pack ? pixels::kPixelPackBuffer : pixels::kPixelUnpackBuffer;
  GLint bound = 0;
  t.glGetIntegerv(binding, &bound);
  if (img.buffer && bound == 0)
    return r.fail("names an offset into a pixel buffer, but none is bound");
  const bool es = es_context(r, t);
  set_store(t, pack, img.store, es);
  if (!img.buffer && bound != 0) t.glBindBuffer(target, 0);
  call(img.ptr);
  if (!img.buffer && bound != 0) t.glBindBuffer(target, static_cast<GLuint>(bound));
  if (img.buffer) set_store(t, pack, pixels::kTight, es);
  return true;
}

// Zero extents for a call whose format/type is unknown: GL still checks the enums and
// raises the error, and reads nothing.
GLsizei ext(const Image& img, GLsizei v) {
  return img.sized ? v : 0;
}

template <class... T>
bool get_all(Reader& r, T&... v) {
  return (r.get(v) && ...);
}

bool d_glTexImage1D(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum target{}, format{}, type{};
  GLint level{}, internalformat{}, border{};
  GLsizei w{};
  Image img;
  if (!get_all(r, target, level, internalformat, w, border, format, type) ||
      !read_image(r, format, type, w, 1, 1, 1, img))
    return false;
  // A NULL image allocates only, so even an unknown format/type keeps its extents.
  return with_image(r, t, false, img, [&](const void* p) {
    t.glTexImage1D(target, level, internalformat, w, border, format, type, p);
  });
}

bool d_glTexImage2D(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum target{}, format{}, type{};
  GLint level{}, internalformat{}, border{};
  GLsizei w{}, h{};
  Image img;
  if (!get_all(r, target, level, internalformat, w, h, border, format, type) ||
      !read_image(r, format, type, w, h, 1, 2, img))
    return false;
  return with_image(r, t, false, img, [&](const void* p) {
    t.glTexImage2D(target, level, internalformat, w, h, border, format, type, p);
  });
}

bool d_glTexImage3D(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum target{}, format{}, type{};
  GLint level{}, internalformat{}, border{};
  GLsizei w{}, h{}, d{};
  Image img;
  if (!get_all(r, target, level, internalformat, w, h, d, border, format, type) ||
      !read_image(r, format, type, w, h, d, 3, img))
    return false;
  return with_image(r, t, false, img, [&](const void* p) {
    t.glTexImage3D(target, level, internalformat, w, h, d, border, format, type, p);
  });
}

bool d_glTexSubImage1D(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum target{}, format{}, type{};
  GLint level{}, x{};
  GLsizei w{};
  Image img;
  if (!get_all(r, target, level, x, w, format, type) ||
      !read_image(r, format, type, w, 1, 1, 1, img))
    return false;
  return with_image(r, t, false, img, [&](const void* p) {
    t.glTexSubImage1D(target, level, x, ext(img, w), format, type, p);
  });
}

bool d_glTexSubImage2D(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum target{}, format{}, type{};
  GLint level{}, x{}, y{};
  GLsizei w{}, h{};
  Image img;
  if (!get_all(r, target, level, x, y, w, h, format, type) ||
      !read_image(r, format, type, w, h, 1, 2, img))
    return false;
  return with_image(r, t, false, img, [&](const void* p) {
    t.glTexSubImage2D(target, level, x, y, ext(img, w), ext(img, h), format, type, p);
  });
}

bool d_glTexSubImage3D(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum target{}, format{}, type{};
  GLint level{}, x{}, y{}, z{};
  GLsizei w{}, h{}, d{};
  Image img;
  if (!get_all(r, target, level, x, y, z, w, h, d, format, type) ||
      !read_image(r, format, type, w, h, d, 3, img))
    return false;
  return with_image(r, t, false, img, [&](const void* p) {
    t.glTexSubImage3D(target, level, x, y, z, ext(img, w), ext(img, h), ext(img, d), format, type,
                      p);
  });
}

bool d_glDrawPixels(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum format{}, type{};
  GLsizei w{}, h{};
  Image img;
  if (!get_all(r, w, h, format, type) || !read_image(r, format, type, w, h, 1, 2, img))
    return false;
  return with_image(r, t, false, img, [&](const void* p) {
    t.glDrawPixels(ext(img, w), ext(img, h), format, type, p);
  });
}

bool d_glBitmap(Reader& r, const DispatchTable& t, ReplySink&) {
  GLsizei w{}, h{};
  GLfloat xo{}, yo{}, xm{}, ym{};
  Image img;
  if (!get_all(r, w, h, xo, yo, xm, ym) ||
      !read_image(r, pixels::kColorIndex, pixels::kBitmap, w, h, 1, 2, img))
    return false;
  // A NULL bitmap is valid: it only moves the raster position.
  return with_image(r, t, false, img, [&](const void* p) {
    t.glBitmap(w, h, xo, yo, xm, ym, static_cast<const GLubyte*>(p));
  });
}

bool d_glPolygonStipple(Reader& r, const DispatchTable& t, ReplySink&) {
  Image img;
  if (!read_image(r, pixels::kColorIndex, pixels::kBitmap, 32, 32, 1, 2, img)) return false;
  if (!img.ptr && !img.buffer) return r.fail("the stipple pattern is NULL");
  return with_image(r, t, false, img,
                    [&](const void* p) { t.glPolygonStipple(static_cast<const GLubyte*>(p)); });
}

// The destination of a pack command: a client read replies with the tight image; a read
// into a pixel buffer replies nothing.
bool read_destination(Reader& r, Image& img) {
  std::uint32_t source = 0;
  if (!r.get(source)) return false;
  if (source == pixels::kSourceClient) return true;
  if (source != pixels::kSourceBuffer)
    return r.fail("unknown pixel destination " + std::to_string(source));
  std::uint64_t offset = 0;
  if (!r.get(offset) || !read_store(r, img.store)) return false;
  img.buffer = true;
  img.ptr = reinterpret_cast<const void*>(static_cast<std::uintptr_t>(offset));
  return true;
}

bool d_glReadPixels(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t id = 0;
  GLint x{}, y{};
  GLsizei w{}, h{};
  GLenum format{}, type{};
  Image img;
  if (!get_all(r, id, x, y, w, h, format, type) || !read_destination(r, img)) return false;
  if (img.buffer) {
    return with_image(r, t, true, img, [&](const void* p) {
      t.glReadPixels(x, y, w, h, format, type, const_cast<void*>(p));
    });
  }
  std::optional<std::uint64_t> tight = pixels::tight_bytes(format, type, w, h, 1);
  ReplyWriter out(reply, id);
  if (!tight) {
    // GL raises the error for the enums; the client wrote nothing and expects nothing.
    if (!with_image(r, t, true, img,
                    [&](const void*) { t.glReadPixels(x, y, 0, 0, format, type, nullptr); }))
      return false;
    out.result<std::uint64_t>(codec::kNullArray);  // a NULL output: its count alone
    out.send();
    return true;
  }
  Output<unsigned char> pixels(r, *tight, "pixels");
  if (!pixels.ok()) return false;
  if (pixels.refused()) {
    out.no_output();
    out.send();
    return true;
  }
  if (!with_image(r, t, true, img,
                  [&](const void*) { t.glReadPixels(x, y, w, h, format, type, pixels.data()); }))
    return false;
  out.output(pixels);
  out.send();
  return true;
}

bool d_glGetPolygonStipple(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t id = 0;
  Image img;
  if (!r.get(id) || !read_destination(r, img)) return false;
  if (img.buffer) {
    return with_image(r, t, true, img, [&](const void* p) {
      t.glGetPolygonStipple(static_cast<GLubyte*>(const_cast<void*>(p)));
    });
  }
  Output<GLubyte> mask(r, 32 * 32 / 8, "mask");
  if (!with_image(r, t, true, img, [&](const void*) { t.glGetPolygonStipple(mask.data()); }))
    return false;
  ReplyWriter out(reply, id);
  out.output(mask);
  out.send();
  return true;
}

bool d_glGetTexImage(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t id = 0;
  GLenum target{}, format{}, type{};
  GLint level{};
  Image img;
  if (!get_all(r, id, target, level, format, type) || !read_destination(r, img)) return false;
  if (img.buffer) {
    return with_image(r, t, true, img, [&](const void* p) {
      t.glGetTexImage(target, level, format, type, const_cast<void*>(p));
    });
  }
  // GL_TEXTURE_WIDTH, GL_TEXTURE_HEIGHT, GL_TEXTURE_DEPTH of the level.
  GLint w = 0, h = 0, d = 0;
  GLenum query_target = target == 0x8513 ? 0x8515 : target;  // a cube map: its +X face's size
  t.glGetTexLevelParameteriv(query_target, level, 0x1000, &w);
  t.glGetTexLevelParameteriv(query_target, level, 0x1001, &h);
  t.glGetTexLevelParameteriv(query_target, level, 0x8071, &d);
  if (target == 0x8513) d = 6;  // the whole cube map (GL 4.5): six faces
  ReplyWriter out(reply, id);
  bool layered = target == 0x806F || target == 0x8C1A || target == 0x8513 || target == 0x9009;
  std::optional<std::uint64_t> tight =
      pixels::tight_bytes(format, type, w, h, layered ? std::max(d, 1) : 1);
  out.result<GLint>(w);
  out.result<GLint>(h);
  out.result<GLint>(d);
  if (!tight || w <= 0 || h <= 0) {
    if (!with_image(r, t, true, img,
                    [&](const void*) { t.glGetTexImage(target, level, format, type, nullptr); }))
      return false;
    out.result<std::uint64_t>(codec::kNullArray);
    out.send();
    return true;
  }
  Output<unsigned char> pixels(r, *tight, "pixels");
  if (!pixels.ok()) return false;
  if (pixels.refused()) {
    out.no_output();
    out.send();
    return true;
  }
  if (!with_image(r, t, true, img, [&](const void*) {
        t.glGetTexImage(target, level, format, type, pixels.data());
      }))
    return false;
  out.output(pixels);
  out.send();
  return true;
}

}  // namespace

void register_pixel_decoders(Unpacker& u) {
  u.set_decoder(slot::glTexImage1D, &d_glTexImage1D);
  u.set_decoder(slot::glTexImage2D, &d_glTexImage2D);
  u.set_decoder(slot::glTexImage3D, &d_glTexImage3D);
  u.set_decoder(slot::glTexSubImage1D, &d_glTexSubImage1D);
  u.set_decoder(slot::glTexSubImage2D, &d_glTexSubImage2D);
  u.set_decoder(slot::glTexSubImage3D, &d_glTexSubImage3D);
  u.set_decoder(slot::glDrawPixels, &d_glDrawPixels);
  u.set_decoder(slot::glBitmap, &d_glBitmap);
  u.set_decoder(slot::glPolygonStipple, &d_glPolygonStipple);
  u.set_decoder(slot::glReadPixels, &d_glReadPixels);
  u.set_decoder(slot::glGetPolygonStipple, &d_glGetPolygonStipple);
  u.set_decoder(slot::glGetTexImage, &d_glGetTexImage);
}

}  // namespace tessera::unpacker
