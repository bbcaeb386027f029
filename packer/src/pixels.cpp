#include "tessera/packer/pixels.h"

#include <algorithm>
#include <cstring>
#include <vector>

namespace tessera::pixels {
namespace {

using codec::kMaxArrayBytes;
using codec::kTooBig;

// Saturating arithmetic: any result over the limit is kTooBig, and kTooBig stays kTooBig
// through further products and sums, so one check at the end covers every step.
std::uint64_t mul(std::uint64_t a, std::uint64_t b) {
  if (a != 0 && b > kMaxArrayBytes / a) return kTooBig;
  return a * b;
}
std::uint64_t add(std::uint64_t a, std::uint64_t b) {
  std::uint64_t s = a + b;  // both are at most kTooBig: no wrap
  return s > kMaxArrayBytes ? kTooBig : s;
}
std::uint64_t round_up(std::uint64_t n, std::uint64_t a) {
  if (n >= kTooBig) return kTooBig;
  return (n + a - 1) / a * a;
}
std::uint64_t alignment_of(GLint a) {
  // glPixelStore refuses anything else, so other values only come from a peer.
  return a == 2 || a == 4 || a == 8 ? static_cast<std::uint64_t>(a) : 1;
}

bool is_tight(const PixelGroup& g, const PixelStore& s, GLsizei w, GLsizei h, GLsizei d, int dims) {
  if ((s.swap_bytes && g.swap_unit > 1) || (g.bitmap && s.lsb_first)) return false;
  Layout a = layout(g, s, w, h, d, dims), b = layout(g, kTight, w, h, d, dims);
  if (a.skip_bytes != 0 || a.skip_bits != 0) return false;
  std::uint64_t rows = codec::elems(h), images = codec::elems(d);
  if (dims == 1) rows = 1;
  if (dims < 3) images = 1;
  if (rows > 1 && a.row_stride != b.row_stride) return false;
  if (images > 1 && a.image_stride != b.image_stride) return false;
  return true;
}

void swap_row(unsigned char* p, std::uint64_t bytes, std::uint32_t unit) {
  for (std::uint64_t i = 0; i + unit <= bytes; i += unit) std::reverse(p + i, p + i + unit);
}

bool get_bit(const unsigned char* row, std::uint64_t bit, bool lsb) {
  unsigned shift = lsb ? bit % 8 : 7 - bit % 8;
  return (row[bit / 8] >> shift) & 1;
}
void set_bit(unsigned char* row, std::uint64_t bit, bool lsb, bool v) {
  unsigned shift = lsb ? bit % 8 : 7 - bit % 8;
  auto m = static_cast<unsigned char>(1u << shift);
  row[bit / 8] = v ? (row[bit / 8] | m) : (row[bit / 8] & ~m);
}

// Visits every row: `client` is the row in memory laid out per `s`, `tight` the same row in
// the tight image. The caller has checked both buffers hold their whole layouts.
template <class F>
void each_row(const PixelGroup& g, const PixelStore& s, GLsizei width, GLsizei height,
              GLsizei depth, int dims, F&& f) {
  if (width <= 0 || height <= 0 || depth <= 0) return;
  Layout a = layout(g, s, width, height, depth, dims);
  Layout t = layout(g, kTight, width, height, depth, dims);
  if (a.extent >= kTooBig || t.extent >= kTooBig) return;
  std::uint64_t rows = dims == 1 ? 1 : static_cast<std::uint64_t>(height);
  std::uint64_t images = dims < 3 ? 1 : static_cast<std::uint64_t>(depth);
  for (std::uint64_t z = 0; z < images; ++z)
    for (std::uint64_t y = 0; y < rows; ++y)
      f(a.skip_bytes + z * a.image_stride + y * a.row_stride, (z * rows + y) * t.row_stride,
        a.skip_bits, t.row_bytes);
}

}  // namespace

std::uint32_t format_components(GLenum format) {
  switch (format) {
    case 0x1900:  // GL_COLOR_INDEX
    case 0x1901:  // GL_STENCIL_INDEX
    case 0x1902:  // GL_DEPTH_COMPONENT
    case 0x1903:  // GL_RED
    case 0x1904:  // GL_GREEN
    case 0x1905:  // GL_BLUE
    case 0x1906:  // GL_ALPHA
    case 0x1909:  // GL_LUMINANCE
    case 0x8D94:  // GL_RED_INTEGER
    case 0x8D95:  // GL_GREEN_INTEGER
    case 0x8D96:  // GL_BLUE_INTEGER
    case 0x8D97:  // GL_ALPHA_INTEGER
    case 0x8D9C:  // GL_LUMINANCE_INTEGER_EXT
      return 1;
    case 0x190A:  // GL_LUMINANCE_ALPHA
    case 0x8227:  // GL_RG
    case 0x8228:  // GL_RG_INTEGER
    case 0x84F9:  // GL_DEPTH_STENCIL
    case 0x8D9D:  // GL_LUMINANCE_ALPHA_INTEGER_EXT
      return 2;
    case 0x1907:  // GL_RGB
    case 0x80E0:  // GL_BGR
    case 0x8D98:  // GL_RGB_INTEGER
    case 0x8D9A:  // GL_BGR_INTEGER
      return 3;
    case 0x1908:  // GL_RGBA
    case 0x80E1:  // GL_BGRA
    case 0x8000:  // GL_ABGR_EXT
    case 0x8D99:  // GL_RGBA_INTEGER
    case 0x8D9B:  // GL_BGRA_INTEGER
      return 4;
  }
  return 0;
}

std::optional<PixelGroup> pixel_group(GLenum format, GLenum type) {
  std::uint32_t n = format_components(format);
  if (type == kBitmap) return PixelGroup{0, 1, true};
  if (n == 0) return std::nullopt;
  switch (type) {
    case 0x1400:  // GL_BYTE
    case 0x1401:  // GL_UNSIGNED_BYTE
      return PixelGroup{n, 1, false};
    case 0x1402:  // GL_SHORT
    case 0x1403:  // GL_UNSIGNED_SHORT
    case 0x140B:  // GL_HALF_FLOAT
    case 0x8D61:  // GL_HALF_FLOAT_OES
      return PixelGroup{2 * n, 2, false};
    case 0x1404:  // GL_INT
    case 0x1405:  // GL_UNSIGNED_INT
    case 0x1406:  // GL_FLOAT
      return PixelGroup{4 * n, 4, false};
    // Packed types hold the whole pixel in one element. A format that does not match the
    // type is GL's error to raise; the size is the type's either way.
    case 0x8032:  // GL_UNSIGNED_BYTE_3_3_2
    case 0x8362:  // GL_UNSIGNED_BYTE_2_3_3_REV
      return PixelGroup{1, 1, false};
    case 0x8033:  // GL_UNSIGNED_SHORT_4_4_4_4
    case 0x8034:  // GL_UNSIGNED_SHORT_5_5_5_1
    case 0x8363:  // GL_UNSIGNED_SHORT_5_6_5
    case 0x8364:  // GL_UNSIGNED_SHORT_5_6_5_REV
    case 0x8365:  // GL_UNSIGNED_SHORT_4_4_4_4_REV
    case 0x8366:  // GL_UNSIGNED_SHORT_1_5_5_5_REV
      return PixelGroup{2, 2, false};
    case 0x8035:  // GL_UNSIGNED_INT_8_8_8_8
    case 0x8036:  // GL_UNSIGNED_INT_10_10_10_2
    case 0x8367:  // GL_UNSIGNED_INT_8_8_8_8_REV
    case 0x8368:  // GL_UNSIGNED_INT_2_10_10_10_REV
    case 0x84FA:  // GL_UNSIGNED_INT_24_8
    case 0x8C3B:  // GL_UNSIGNED_INT_10F_11F_11F_REV
    case 0x8C3E:  // GL_UNSIGNED_INT_5_9_9_9_REV
      return PixelGroup{4, 4, false};
    case 0x8DAD:  // GL_FLOAT_32_UNSIGNED_INT_24_8_REV: a float and a 32-bit word
      return PixelGroup{8, 4, false};
  }
  return std::nullopt;
}

Layout layout(const PixelGroup& g, const PixelStore& s, GLsizei width, GLsizei height,
              GLsizei depth, int dims) {
  Layout l;
  std::uint64_t w = codec::elems(width), h = codec::elems(height), d = codec::elems(depth);
  if (dims == 1) h = 1;
  if (dims < 3) d = 1;
  const std::uint64_t a = alignment_of(s.alignment);
  const std::uint64_t row_pixels = s.row_length > 0 ? static_cast<std::uint64_t>(s.row_length) : w;
  const std::uint64_t skip_pixels = codec::elems(s.skip_pixels);
  std::uint64_t first_row_bytes;  // bytes of a row from the row's first byte the image uses
  if (g.bitmap) {
    l.row_bytes = (w + 7) / 8;
    l.row_stride = round_up((row_pixels + 7) / 8, a);
    l.skip_bits = static_cast<std::uint32_t>(skip_pixels % 8);
    l.skip_bytes = skip_pixels / 8;
    first_row_bytes = (l.skip_bits + w + 7) / 8;
  } else {
    l.row_bytes = mul(w, g.bytes);
    l.row_stride = round_up(mul(row_pixels, g.bytes), a);
    l.skip_bytes = mul(skip_pixels, g.bytes);
    first_row_bytes = l.row_bytes;
  }
  const std::uint64_t image_rows =
      dims == 3 && s.image_height > 0 ? static_cast<std::uint64_t>(s.image_height) : h;
  l.image_stride = mul(l.row_stride, image_rows);
  l.skip_bytes = add(l.skip_bytes, mul(codec::elems(s.skip_rows), l.row_stride));
  if (dims == 3) l.skip_bytes = add(l.skip_bytes, mul(codec::elems(s.skip_images), l.image_stride));
  if (w == 0 || h == 0 || d == 0) {
    l.extent = 0;
    return l;
  }
  l.extent = add(add(l.skip_bytes, mul(d - 1, l.image_stride)),
                 add(mul(h - 1, l.row_stride), first_row_bytes));
  return l;
}

std::optional<std::uint64_t> tight_bytes(GLenum format, GLenum type, GLsizei width, GLsizei height,
                                         GLsizei depth) {
  std::optional<PixelGroup> g = pixel_group(format, type);
  if (!g) return std::nullopt;
  return layout(*g, kTight, width, height, depth, 3).extent;
}

void gather(const PixelGroup& g, const PixelStore& s, GLsizei width, GLsizei height, GLsizei depth,
            int dims, const void* src, void* dst) {
  auto* in = static_cast<const unsigned char*>(src);
  auto* out = static_cast<unsigned char*>(dst);
  const bool lsb = s.lsb_first != 0;
  each_row(g, s, width, height, depth, dims,
           [&](std::uint64_t from, std::uint64_t to, std::uint32_t bit0, std::uint64_t n) {
             if (g.bitmap && (bit0 != 0 || lsb)) {
               std::memset(out + to, 0, n);
               for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(width); ++i)
                 set_bit(out + to, i, false, get_bit(in + from, bit0 + i, lsb));
               return;
             }
             std::memcpy(out + to, in + from, n);
             if (s.swap_bytes && g.swap_unit > 1) swap_row(out + to, n, g.swap_unit);
           });
}

void scatter(const PixelGroup& g, const PixelStore& s, GLsizei width, GLsizei height, GLsizei depth,
             int dims, const void* src, void* dst) {
  auto* in = static_cast<const unsigned char*>(src);
  auto* out = static_cast<unsigned char*>(dst);
  const bool lsb = s.lsb_first != 0;
  each_row(g, s, width, height, depth, dims,
           [&](std::uint64_t to, std::uint64_t from, std::uint32_t bit0, std::uint64_t n) {
             if (g.bitmap && (bit0 != 0 || lsb)) {
               for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(width); ++i)
                 set_bit(out + to, bit0 + i, lsb, get_bit(in + from, i, false));
               return;
             }
             std::memcpy(out + to, in + from, n);
             if (s.swap_bytes && g.swap_unit > 1) swap_row(out + to, n, g.swap_unit);
           });
}

namespace {

// What one call's pixel operand needs: its group (if known), tight size, and the scratch
// copy it goes from when the program's layout is not already tight. The scratch must live
// until Packer::end(): a large array leaves straight from it.
struct Prepared {
  std::optional<PixelGroup> group;
  std::optional<std::uint64_t> tight;
  std::vector<unsigned char> scratch;
};

Prepared prepare(GLenum format, GLenum type, GLsizei w, GLsizei h, GLsizei d, int dims) {
  Prepared p;
  p.group = pixel_group(format, type);
  if (p.group) p.tight = layout(*p.group, kTight, w, h, d, dims).extent;
  return p;
}

void put_store(packer::Packer& pk, const PixelStore& s) {
  for (GLint v : {s.alignment, s.row_length, s.image_height, s.skip_pixels, s.skip_rows,
                  s.skip_images, s.swap_bytes, s.lsb_first})
    pk.put<GLint>(v);
}

void put_source(packer::Packer& pk, const Source& src, Prepared& p, GLsizei w, GLsizei h, GLsizei d,
                int dims) {
  if (src.buffer) {
    pk.put<std::uint32_t>(kSourceBuffer);
    pk.put<std::uint64_t>(src.offset);
    put_store(pk, src.store ? *src.store : PixelStore{});
    return;
  }
  pk.put<std::uint32_t>(kSourceClient);
  if (!src.data || !p.group || !p.tight || *p.tight >= codec::kTooBig) {
    pk.array(nullptr, 0);
    return;
  }
  const PixelStore& s = src.store ? *src.store : PixelStore{};
  if (is_tight(*p.group, s, w, h, d, dims)) {
    pk.array(src.data, *p.tight);
    return;
  }
  p.scratch.resize(*p.tight);
  gather(*p.group, s, w, h, d, dims, src.data, p.scratch.data());
  pk.array(p.scratch.data(), *p.tight);
}

// Header, `scalars` 4- or 8-byte cells, and the pixel operand.
std::uint64_t command_bytes(int scalars, const Source& src, const Prepared& p) {
  return 8 + 8 * static_cast<std::uint64_t>(scalars) + operand_bytes(src, p.tight);
}

// Where a read's pixels go: client memory (the REPLY carries them) or a pack buffer.
void put_destination(packer::Packer& pk, const Source& dst) {
  pk.put<std::uint32_t>(dst.buffer ? kSourceBuffer : kSourceClient);
  if (dst.buffer) {
    pk.put<std::uint64_t>(dst.offset);
    put_store(pk, dst.store ? *dst.store : PixelStore{});
  }
}

}  // namespace

std::uint64_t operand_bytes(const Source& src, std::optional<std::uint64_t> tight) {
  if (src.buffer) return 8 + 8 + 8 * 8;
  if (!src.data || !tight) return 8 + 8;
  // Too large an image makes the command too large, so Packer::begin drops it with a message.
  if (*tight >= codec::kTooBig) return codec::kTooBig;
  return 8 + codec::array_cell(*tight);
}

bool pack_glTexImage1D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                       GLint internalformat, GLsizei width, GLint border, GLenum format,
                       GLenum type) {
  Prepared p = prepare(format, type, width, 1, 1, 1);
  pk.begin(kCommands[slot::glTexImage1D].opcode, command_bytes(7, src, p));
  for (GLint v : {static_cast<GLint>(target), level, internalformat, width, border,
                  static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_source(pk, src, p, width, 1, 1, 1);
  pk.end();
  return p.group.has_value();
}

bool pack_glTexImage2D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                       GLint internalformat, GLsizei width, GLsizei height, GLint border,
                       GLenum format, GLenum type) {
  Prepared p = prepare(format, type, width, height, 1, 2);
  pk.begin(kCommands[slot::glTexImage2D].opcode, command_bytes(8, src, p));
  for (GLint v : {static_cast<GLint>(target), level, internalformat, width, height, border,
                  static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_source(pk, src, p, width, height, 1, 2);
  pk.end();
  return p.group.has_value();
}

bool pack_glTexImage3D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                       GLint internalformat, GLsizei width, GLsizei height, GLsizei depth,
                       GLint border, GLenum format, GLenum type) {
  Prepared p = prepare(format, type, width, height, depth, 3);
  pk.begin(kCommands[slot::glTexImage3D].opcode, command_bytes(9, src, p));
  for (GLint v : {static_cast<GLint>(target), level, internalformat, width, height, depth, border,
                  static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_source(pk, src, p, width, height, depth, 3);
  pk.end();
  return p.group.has_value();
}

bool pack_glTexSubImage1D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                          GLint xoffset, GLsizei width, GLenum format, GLenum type) {
  Prepared p = prepare(format, type, width, 1, 1, 1);
  pk.begin(kCommands[slot::glTexSubImage1D].opcode, command_bytes(6, src, p));
  for (GLint v : {static_cast<GLint>(target), level, xoffset, width, static_cast<GLint>(format),
                  static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_source(pk, src, p, width, 1, 1, 1);
  pk.end();
  return p.group.has_value();
}

bool pack_glTexSubImage2D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                          GLint xoffset, GLint yoffset, GLsizei width, GLsizei height,
                          GLenum format, GLenum type) {
  Prepared p = prepare(format, type, width, height, 1, 2);
  pk.begin(kCommands[slot::glTexSubImage2D].opcode, command_bytes(8, src, p));
  for (GLint v : {static_cast<GLint>(target), level, xoffset, yoffset, width, height,
                  static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_source(pk, src, p, width, height, 1, 2);
  pk.end();
  return p.group.has_value();
}

bool pack_glTexSubImage3D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                          GLint xoffset, GLint yoffset, GLint zoffset, GLsizei width,
                          GLsizei height, GLsizei depth, GLenum format, GLenum type) {
  Prepared p = prepare(format, type, width, height, depth, 3);
  pk.begin(kCommands[slot::glTexSubImage3D].opcode, command_bytes(11, src, p));
  for (GLint v : {static_cast<GLint>(target), level, xoffset, yoffset, zoffset, width, height,
                  depth, static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_source(pk, src, p, width, height, depth, 3);
  pk.end();
  return p.group.has_value();
}

bool pack_glDrawPixels(packer::Packer& pk, const Source& src, GLsizei width, GLsizei height,
                       GLenum format, GLenum type) {
  Prepared p = prepare(format, type, width, height, 1, 2);
  pk.begin(kCommands[slot::glDrawPixels].opcode, command_bytes(4, src, p));
  for (GLint v : {width, height, static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_source(pk, src, p, width, height, 1, 2);
  pk.end();
  return p.group.has_value();
}

void pack_glBitmap(packer::Packer& pk, const Source& src, GLsizei width, GLsizei height,
                   GLfloat xorig, GLfloat yorig, GLfloat xmove, GLfloat ymove) {
  Prepared p = prepare(kColorIndex, kBitmap, width, height, 1, 2);
  pk.begin(kCommands[slot::glBitmap].opcode, command_bytes(6, src, p));
  pk.put<GLsizei>(width);
  pk.put<GLsizei>(height);
  for (GLfloat v : {xorig, yorig, xmove, ymove}) pk.put<GLfloat>(v);
  put_source(pk, src, p, width, height, 1, 2);
  pk.end();
}

void pack_glPolygonStipple(packer::Packer& pk, const Source& src) {
  Prepared p = prepare(kColorIndex, kBitmap, 32, 32, 1, 2);
  pk.begin(kCommands[slot::glPolygonStipple].opcode, command_bytes(0, src, p));
  put_source(pk, src, p, 32, 32, 1, 2);
  pk.end();
}

void pack_glReadPixels(packer::Packer& pk, std::uint64_t request_id, const Source& dst, GLint x,
                       GLint y, GLsizei width, GLsizei height, GLenum format, GLenum type) {
  pk.begin(kCommands[slot::glReadPixels].opcode, 8 + 8 + 8 * 6 + 8 + 8 + 8 * 8);
  pk.put<std::uint64_t>(request_id);
  for (GLint v : {x, y, width, height, static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_destination(pk, dst);
  pk.end();
}

void pack_glGetPolygonStipple(packer::Packer& pk, std::uint64_t request_id, const Source& dst) {
  pk.begin(kCommands[slot::glGetPolygonStipple].opcode, 8 + 8 + 8 + 8 + 8 * 8);
  pk.put<std::uint64_t>(request_id);
  put_destination(pk, dst);
  pk.end();
}

void pack_glGetTexImage(packer::Packer& pk, std::uint64_t request_id, const Source& dst,
                        GLenum target, GLint level, GLenum format, GLenum type) {
  pk.begin(kCommands[slot::glGetTexImage].opcode, 8 + 8 + 8 * 4 + 8 + 8 + 8 * 8);
  pk.put<std::uint64_t>(request_id);
  for (GLint v :
       {static_cast<GLint>(target), level, static_cast<GLint>(format), static_cast<GLint>(type)})
    pk.put<GLint>(v);
  put_destination(pk, dst);
  pk.end();
}

}  // namespace tessera::pixels
