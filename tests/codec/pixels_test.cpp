// Pixel transfer: the GL image size rules, the gather/scatter between the program's layout
// and the tight wire image, encode -> decode of every pixel command, and malformed pixel
// operands refused.

#include <gtest/gtest.h>

#include <cstring>
#include <functional>

#include "codec_test_support.h"
#include "tessera/packer/pixels.h"
#include "tessera/spu/chain.h"
#include "tessera/unpacker/pixel_decoders.h"

namespace tessera::codec_test {
namespace {

using pixels::layout;
using pixels::PixelGroup;
using pixels::PixelStore;

constexpr GLenum kRGB = 0x1907, kRGBA = 0x1908, kUByte = 0x1401, kUShort = 0x1403, kFloat = 0x1406,
                 kTexture2D = 0x0DE1;

PixelStore store_with(GLint alignment) {
  PixelStore s;
  s.alignment = alignment;
  return s;
}

TEST(PixelSizes, OddWidthsArePaddedToTheAlignment) {
  PixelGroup rgb = *pixels::pixel_group(kRGB, kUByte);
  EXPECT_EQ(rgb.bytes, 3u);
  auto l = layout(rgb, store_with(4), 37, 3, 1, 2);
  EXPECT_EQ(l.row_bytes, 111u);
  EXPECT_EQ(l.row_stride, 112u);
  EXPECT_EQ(l.extent, 2 * 112u + 111u);  // the last row needs no padding
  EXPECT_EQ(layout(rgb, store_with(8), 37, 3, 1, 2).row_stride, 112u);
  EXPECT_EQ(layout(rgb, store_with(1), 37, 3, 1, 2).row_stride, 111u);
  EXPECT_EQ(*pixels::tight_bytes(kRGB, kUByte, 37, 3, 1), 333u);
  // Elements at least as large as the alignment are never padded.
  EXPECT_EQ(layout(*pixels::pixel_group(kRGB, kFloat), store_with(4), 5, 2, 1, 2).row_stride, 60u);
}

TEST(PixelSizes, RowLengthAndSkips) {
  PixelStore s;
  s.row_length = 50;
  s.skip_pixels = 2;
  s.skip_rows = 3;
  auto l = layout(*pixels::pixel_group(kRGBA, kUByte), s, 10, 4, 1, 2);
  EXPECT_EQ(l.row_stride, 200u);
  EXPECT_EQ(l.skip_bytes, 2 * 4u + 3 * 200u);
  EXPECT_EQ(l.extent, 608u + 3 * 200u + 40u);
}

TEST(PixelSizes, ImageHeightAndSkipImagesApplyTo3DOnly) {
  PixelStore s = store_with(1);
  s.image_height = 6;
  s.skip_images = 1;
  PixelGroup rgb = *pixels::pixel_group(kRGB, kUByte);
  auto l3 = layout(rgb, s, 2, 3, 2, 3);
  EXPECT_EQ(l3.image_stride, 36u);
  EXPECT_EQ(l3.skip_bytes, 36u);
  EXPECT_EQ(l3.extent, 36u + 36u + 2 * 6u + 6u);
  auto l2 = layout(rgb, s, 2, 3, 2, 2);
  EXPECT_EQ(l2.skip_bytes, 0u);
  EXPECT_EQ(l2.extent, 18u);
  EXPECT_EQ(*pixels::tight_bytes(kRGB, kUByte, 2, 3, 2), 36u);
}

TEST(PixelSizes, BitmapsAreOneBitPerPixel) {
  PixelGroup bm = *pixels::pixel_group(pixels::kColorIndex, pixels::kBitmap);
  EXPECT_TRUE(bm.bitmap);
  auto l = layout(bm, store_with(4), 12, 12, 1, 2);
  EXPECT_EQ(l.row_bytes, 2u);
  EXPECT_EQ(l.row_stride, 4u);
  EXPECT_EQ(l.extent, 11 * 4u + 2u);
  EXPECT_EQ(layout(bm, store_with(1), 12, 12, 1, 2).extent, 24u);
  EXPECT_EQ(layout(bm, store_with(4), 32, 32, 1, 2).extent, 128u);  // a polygon stipple
  PixelStore s = store_with(1);
  s.skip_pixels = 11;
  auto sk = layout(bm, s, 12, 1, 1, 2);
  EXPECT_EQ(sk.skip_bytes, 1u);
  EXPECT_EQ(sk.skip_bits, 3u);
  EXPECT_EQ(sk.extent, 1u + 2u);  // bits 3..14 of the bytes after the first
}

TEST(PixelSizes, PackedTypesUnknownEnumsAndOverflow) {
  EXPECT_EQ(pixels::pixel_group(kRGB, 0x8363)->bytes, 2u);     // GL_UNSIGNED_SHORT_5_6_5
  EXPECT_EQ(pixels::pixel_group(kRGBA, 0x8367)->bytes, 4u);    // GL_UNSIGNED_INT_8_8_8_8_REV
  EXPECT_EQ(pixels::pixel_group(kRGBA, 0x8368)->bytes, 4u);    // GL_UNSIGNED_INT_2_10_10_10_REV
  EXPECT_EQ(pixels::pixel_group(0x84F9, 0x84FA)->bytes, 4u);   // DEPTH_STENCIL, 24_8
  EXPECT_EQ(pixels::pixel_group(0x84F9, 0x8DAD)->bytes, 8u);   // FLOAT_32_UNSIGNED_INT_24_8_REV
  EXPECT_EQ(pixels::pixel_group(0x8D99, 0x1404)->bytes, 16u);  // RGBA_INTEGER, INT
  EXPECT_EQ(pixels::pixel_group(0x80E1, 0x140B)->bytes, 8u);   // BGRA, HALF_FLOAT
  EXPECT_FALSE(pixels::pixel_group(0x1234, kUByte));
  EXPECT_FALSE(pixels::pixel_group(kRGB, 0x1234));
  EXPECT_EQ(*pixels::tight_bytes(kRGBA, kFloat, 0x7fffffff, 0x7fffffff, 0x7fffffff),
            codec::kTooBig);
  EXPECT_EQ(*pixels::tight_bytes(kRGBA, kFloat, 1 << 16, 1 << 16, 1), codec::kTooBig);
  EXPECT_EQ(*pixels::tight_bytes(kRGBA, kUByte, -5, 4, 1), 0u);
}

TEST(PixelCopies, GatherAndScatterInvertEachOther) {
  PixelGroup rgb = *pixels::pixel_group(kRGB, kUByte);
  PixelStore s = store_with(4);
  s.row_length = 40;
  s.skip_rows = 1;
  s.skip_pixels = 2;
  std::vector<unsigned char> app = pattern(layout(rgb, s, 37, 3, 1, 2).extent);
  std::vector<unsigned char> tight(333);
  pixels::gather(rgb, s, 37, 3, 1, 2, app.data(), tight.data());
  for (int y = 0; y < 3; ++y)
    EXPECT_EQ(std::memcmp(tight.data() + y * 111, app.data() + 120 + 6 + y * 120, 111), 0);
  std::vector<unsigned char> back(app.size(), 0xEE);
  pixels::scatter(rgb, s, 37, 3, 1, 2, tight.data(), back.data());
  for (int y = 0; y < 3; ++y)
    EXPECT_EQ(std::memcmp(back.data() + 126 + y * 120, app.data() + 126 + y * 120, 111), 0);
  EXPECT_EQ(back[0], 0xEE);  // skipped bytes are not written
  EXPECT_EQ(back[126 + 111], 0xEE);
}

TEST(PixelCopies, SwapBytesAndLsbFirst) {
  PixelGroup us = *pixels::pixel_group(0x1909 /* LUMINANCE */, kUShort);
  PixelStore s = store_with(1);
  s.swap_bytes = 1;
  const unsigned char in[4] = {1, 2, 3, 4};
  unsigned char out[4];
  pixels::gather(us, s, 2, 1, 1, 2, in, out);
  EXPECT_EQ(out[0], 2);
  EXPECT_EQ(out[1], 1);
  EXPECT_EQ(out[3], 3);
  PixelGroup bm = *pixels::pixel_group(pixels::kColorIndex, pixels::kBitmap);
  PixelStore l = store_with(1);
  l.lsb_first = 1;
  l.skip_pixels = 1;
  const unsigned char bits[2] = {0x02, 0x01};  // LSB first, skip 1: pixels 0 and 7 are set
  unsigned char msb[1] = {};
  pixels::gather(bm, l, 8, 1, 1, 2, bits, msb);
  EXPECT_EQ(msb[0], 0x81);
  unsigned char again[2] = {};
  pixels::scatter(bm, l, 8, 1, 1, 2, msb, again);
  EXPECT_EQ(again[0], 0x02);
  EXPECT_EQ(again[1], 0x01);
}

// A server table that records what the pixel decoders call.
struct Recorder {
  DispatchTable t{};
  std::vector<std::pair<GLenum, GLint>> stores;
  std::vector<unsigned char> data;
  const void* pointer = reinterpret_cast<const void*>(1);
  GLsizei w = -1, h = -1;
  GLint unpack_bound = 0, pack_bound = 0;
  std::vector<std::pair<GLenum, GLuint>> binds;
  int calls = 0;

  static Recorder* self(void* s) { return static_cast<Recorder*>(s); }
  void take(GLsizei width, GLsizei height, const void* p, std::uint64_t bytes) {
    ++calls;
    w = width;
    h = height;
    pointer = p;
    if (p && reinterpret_cast<std::uintptr_t>(p) > 4096) {
      auto* b = static_cast<const unsigned char*>(p);
      data.assign(b, b + bytes);
    }
  }
  Recorder() {
    fill_zero(t);
    t.glPixelStorei = {[](void* s, GLenum p, GLint v) { self(s)->stores.push_back({p, v}); }, this};
    t.glGetIntegerv = {[](void* s, GLenum p, GLint* v) {
                         if (p == pixels::kPixelUnpackBufferBinding) *v = self(s)->unpack_bound;
                         if (p == pixels::kPixelPackBufferBinding) *v = self(s)->pack_bound;
                       },
                       this};
    t.glBindBuffer = {[](void* s, GLenum target, GLuint b) {
                        self(s)->binds.push_back({target, b});
                      },
                      this};
    t.glTexImage2D = {
        [](void* s, GLenum, GLint, GLint, GLsizei w, GLsizei h, GLint, GLenum f, GLenum ty,
           const void* p) { self(s)->take(w, h, p, *pixels::tight_bytes(f, ty, w, h, 1)); },
        this};
    t.glTexSubImage3D = {[](void* s, GLenum, GLint, GLint, GLint, GLint, GLsizei w, GLsizei h,
                            GLsizei d, GLenum f, GLenum ty, const void* p) {
                           self(s)->take(w, h, p, *pixels::tight_bytes(f, ty, w, h, d));
                         },
                         this};
    t.glDrawPixels = {[](void* s, GLsizei w, GLsizei h, GLenum f, GLenum ty, const void* p) {
                        auto n = pixels::tight_bytes(f, ty, w, h, 1);
                        self(s)->take(w, h, p, n ? *n : 0);
                      },
                      this};
    t.glBitmap = {
        [](void* s, GLsizei w, GLsizei h, GLfloat, GLfloat, GLfloat, GLfloat, const GLubyte* p) {
          self(s)->take(w, h, p, *pixels::tight_bytes(0x1900, pixels::kBitmap, w, h, 1));
        },
        this};
    t.glPolygonStipple = {[](void* s, const GLubyte* p) { self(s)->take(32, 32, p, 128); }, this};
    t.glReadPixels = {
        [](void* s, GLint, GLint, GLsizei w, GLsizei h, GLenum f, GLenum ty, void* p) {
          self(s)->take(w, h, p, 0);
          if (p && reinterpret_cast<std::uintptr_t>(p) > 4096) {
            auto n = *pixels::tight_bytes(f, ty, w, h, 1);
            auto v = pattern(n);
            std::memcpy(p, v.data(), n);
          }
        },
        this};
  }
  GLint last_store(GLenum pname) const {
    for (auto it = stores.rbegin(); it != stores.rend(); ++it)
      if (it->first == pname) return it->second;
    return -1;
  }
};

std::string decode(const std::vector<std::byte>& p, Recorder& rec, NoReplies* replies = nullptr) {
  unpacker::Unpacker u;
  unpacker::register_pixel_decoders(u);
  NoReplies local;
  std::string error;
  if (u.decode(p, rec.t, replies ? *replies : local, &error)) return "";
  return error;
}

std::vector<std::byte> packed(const std::function<void(packer::Packer&)>& f) {
  CaptureSink sink;
  packer::Packer pk(sink);
  f(pk);
  pk.flush();
  return sink.payloads.at(0);
}

TEST(PixelCodec, TexImageArrivesTightWithTightStore) {
  PixelStore unpack = store_with(4);
  std::vector<unsigned char> app = pattern(2 * 112 + 111);
  pixels::Source src{app.data(), false, 0, &unpack};
  auto p = packed([&](packer::Packer& pk) {
    EXPECT_TRUE(pixels::pack_glTexImage2D(pk, src, kTexture2D, 0, kRGB, 37, 3, 0, kRGB, kUByte));
  });
  Recorder rec;
  ASSERT_EQ(decode(p, rec), "");
  EXPECT_EQ(rec.w, 37);
  EXPECT_EQ(rec.h, 3);
  ASSERT_EQ(rec.data.size(), 333u);
  for (int y = 0; y < 3; ++y)
    EXPECT_EQ(std::memcmp(rec.data.data() + y * 111, app.data() + y * 112, 111), 0);
  EXPECT_EQ(rec.last_store(pixels::kUnpackAlignment), 1);
  EXPECT_EQ(rec.last_store(pixels::kUnpackRowLength), 0);
  EXPECT_EQ(rec.last_store(pixels::kUnpackSwapBytes), 0);
  EXPECT_TRUE(rec.binds.empty());
}

TEST(PixelCodec, NullImageAllocatesOnly) {
  PixelStore unpack;
  pixels::Source src{nullptr, false, 0, &unpack};
  auto p = packed([&](packer::Packer& pk) {
    pixels::pack_glTexImage2D(pk, src, kTexture2D, 0, kRGBA, 64, 64, 0, kRGBA, kUByte);
  });
  Recorder rec;
  ASSERT_EQ(decode(p, rec), "");
  EXPECT_EQ(rec.calls, 1);
  EXPECT_EQ(rec.pointer, nullptr);
  EXPECT_EQ(rec.w, 64);
}

TEST(PixelCodec, SubImage3DAndBitmapAndStipple) {
  PixelStore unpack = store_with(1);
  unpack.image_height = 4;
  std::vector<unsigned char> app = pattern(2 * 4 * 6);
  pixels::Source src{app.data(), false, 0, &unpack};
  auto p = packed([&](packer::Packer& pk) {
    pixels::pack_glTexSubImage3D(pk, src, 0x806F, 0, 1, 2, 3, 2, 3, 2, kRGB, kUByte);
  });
  Recorder rec;
  ASSERT_EQ(decode(p, rec), "");
  ASSERT_EQ(rec.data.size(), 36u);
  EXPECT_EQ(std::memcmp(rec.data.data() + 18, app.data() + 24, 18), 0);  // the second image
  EXPECT_EQ(rec.last_store(pixels::kUnpackImageHeight), 0);

  PixelStore four = store_with(4);
  std::vector<unsigned char> arrow = pattern(12 * 4);
  pixels::Source bm{arrow.data(), false, 0, &four};
  Recorder r2;
  ASSERT_EQ(decode(packed([&](packer::Packer& pk) {
                     pixels::pack_glBitmap(pk, bm, 12, 12, 0, 0, 15, 2);
                   }),
                   r2),
            "");
  ASSERT_EQ(r2.data.size(), 24u);
  EXPECT_EQ(r2.data[2], arrow[4]);
  // A stipple is 32 rows of 32 bits, whatever the bitmap before it (ASan found this test
  // reading 128 bytes from the bitmap's 48).
  std::vector<unsigned char> mask = pattern(32 * 4);
  pixels::Source stipple{mask.data(), false, 0, &four};
  Recorder r3;
  ASSERT_EQ(
      decode(packed([&](packer::Packer& pk) { pixels::pack_glPolygonStipple(pk, stipple); }), r3),
      "");
  EXPECT_EQ(r3.data.size(), 128u);
  // A NULL bitmap only moves the raster position.
  pixels::Source none{nullptr, false, 0, &four};
  Recorder r4;
  ASSERT_EQ(decode(packed([&](packer::Packer& pk) {
                     pixels::pack_glBitmap(pk, none, 0, 0, 0, 0, 15, 2);
                   }),
                   r4),
            "");
  EXPECT_EQ(r4.calls, 1);
  EXPECT_EQ(r4.pointer, nullptr);
}

TEST(PixelCodec, PixelBufferOffsetsCarryTheClientStore) {
  PixelStore unpack = store_with(2);
  unpack.row_length = 9;
  pixels::Source src{nullptr, true, 64, &unpack};
  auto p =
      packed([&](packer::Packer& pk) { pixels::pack_glDrawPixels(pk, src, 7, 5, kRGBA, kUByte); });
  Recorder rec;
  rec.unpack_bound = 3;
  ASSERT_EQ(decode(p, rec), "");
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(rec.pointer), 64u);
  EXPECT_EQ(rec.w, 7);
  // The client's store for the call, tight again after it.
  ASSERT_GE(rec.stores.size(), 16u);
  EXPECT_EQ(rec.stores[0].second, 2);
  EXPECT_EQ(rec.stores[1].second, 9);
  EXPECT_EQ(rec.last_store(pixels::kUnpackAlignment), 1);
  EXPECT_EQ(rec.last_store(pixels::kUnpackRowLength), 0);
  // An offset with no buffer bound on the server is never used as a pointer.
  Recorder unbound;
  std::string e = decode(p, unbound);
  EXPECT_NE(e.find("glDrawPixels: names an offset into a pixel buffer, but none is bound"),
            std::string::npos)
      << e;
  EXPECT_EQ(unbound.calls, 0);
}

TEST(PixelCodec, ClientImagesAreNotReadThroughABoundServerBuffer) {
  PixelStore unpack;
  std::vector<unsigned char> app = pattern(16);
  pixels::Source src{app.data(), false, 0, &unpack};
  Recorder rec;
  rec.unpack_bound = 7;
  ASSERT_EQ(decode(packed([&](packer::Packer& pk) {
                     pixels::pack_glDrawPixels(pk, src, 2, 2, kRGBA, kUByte);
                   }),
                   rec),
            "");
  ASSERT_EQ(rec.binds.size(), 2u);
  EXPECT_EQ(rec.binds[0].second, 0u);
  EXPECT_EQ(rec.binds[1].second, 7u);
  EXPECT_EQ(rec.data.size(), 16u);
}

TEST(PixelCodec, UnknownFormatGoesWithoutDataAndZeroExtents) {
  PixelStore unpack;
  std::vector<unsigned char> app = pattern(64);
  pixels::Source src{app.data(), false, 0, &unpack};
  bool known = true;
  auto p = packed([&](packer::Packer& pk) {
    known = pixels::pack_glDrawPixels(pk, src, 4, 4, 0x1234, kUByte);
  });
  EXPECT_FALSE(known);
  Recorder rec;
  ASSERT_EQ(decode(p, rec), "");
  EXPECT_EQ(rec.calls, 1);  // GL sees the enum and raises the error
  EXPECT_EQ(rec.w, 0);
  EXPECT_EQ(rec.pointer, nullptr);
}

TEST(PixelCodec, ReadPixelsRepliesTightAndTheClientScatters) {
  CaptureSink sink;
  packer::Packer pk(sink);
  pixels::Source dst{nullptr, false, 0, nullptr};
  pixels::pack_glReadPixels(pk, 77, dst, 0, 0, 5, 2, kRGB, kUByte);
  pk.flush();
  Recorder rec;
  NoReplies replies;
  ASSERT_EQ(decode(sink.payloads.at(0), rec, &replies), "");
  EXPECT_EQ(rec.last_store(pixels::kPackAlignment), 1);
  ASSERT_EQ(replies.replies.size(), 1u);
  const auto& r = replies.replies[0];
  std::uint64_t id = 0;
  std::memcpy(&id, r.data(), 8);
  EXPECT_EQ(id, 77u);
  packer::ReplyReader rr(std::span<const std::byte>(r).subspan(8), "glReadPixels");
  std::vector<unsigned char> tight(30);
  rr.output(tight.data(), tight.size());
  ASSERT_TRUE(rr.ok());
  EXPECT_EQ(tight, pattern(30));
  // The program asked for alignment 4: rows of 15 bytes land 16 apart.
  std::vector<unsigned char> app(32, 0xEE);
  PixelStore pack = store_with(4);
  pixels::scatter(*pixels::pixel_group(kRGB, kUByte), pack, 5, 2, 1, 2, tight.data(), app.data());
  EXPECT_EQ(std::memcmp(app.data() + 16, tight.data() + 15, 15), 0);
  EXPECT_EQ(app[15], 0xEE);
}

TEST(PixelCodec, ReadPixelsIntoAPackBufferHasNoReply) {
  CaptureSink sink;
  packer::Packer pk(sink);
  PixelStore pack = store_with(8);
  pixels::Source dst{nullptr, true, 8, &pack};
  pixels::pack_glReadPixels(pk, 0, dst, 0, 0, 5, 2, kRGB, kUByte);
  pk.flush();
  Recorder rec;
  rec.pack_bound = 2;
  NoReplies replies;
  ASSERT_EQ(decode(sink.payloads.at(0), rec, &replies), "");
  EXPECT_TRUE(replies.replies.empty());
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(rec.pointer), 8u);
  EXPECT_EQ(rec.stores[0], (std::pair<GLenum, GLint>(pixels::kPackAlignment, 8)));
}

void set_u64(std::vector<std::byte>& p, std::size_t at, std::uint64_t v) {
  std::memcpy(p.data() + at, &v, 8);
}

TEST(PixelCodec, MalformedPixelOperandsAreRefused) {
  PixelStore unpack;
  std::vector<unsigned char> app = pattern(4 * 4 * 4);
  pixels::Source src{app.data(), false, 0, &unpack};
  auto good =
      packed([&](packer::Packer& pk) { pixels::pack_glDrawPixels(pk, src, 4, 4, kRGBA, kUByte); });
  // Header 8, four scalars, the source at 24, the byte count at 32.
  auto p = good;
  set_u64(p, 32, 60);
  Recorder rec;
  std::string e = decode(p, rec);
  EXPECT_NE(e.find("glDrawPixels: array pixels declares 60 bytes, its other operands say 64"),
            std::string::npos)
      << e;
  EXPECT_EQ(rec.calls, 0);
  // Extents that say more than the command holds.
  p = good;
  std::uint32_t big = 1 << 14;
  std::memcpy(p.data() + 8, &big, 4);
  std::memcpy(p.data() + 12, &big, 4);
  set_u64(p, 32, std::uint64_t{big} * big * 4);
  e = decode(p, rec);
  EXPECT_NE(e.find("command ends before the end of an array"), std::string::npos) << e;
  // Overflowing extents.
  p = good;
  std::uint32_t huge = 0x7fffffff;
  std::memcpy(p.data() + 8, &huge, 4);
  std::memcpy(p.data() + 12, &huge, 4);
  e = decode(p, rec);
  EXPECT_NE(e.find("larger than the 1073741824-byte limit"), std::string::npos) << e;
  // Data with a format nobody can size.
  p = good;
  std::uint32_t bad_format = 0x1234;
  std::memcpy(p.data() + 16, &bad_format, 4);
  e = decode(p, rec);
  EXPECT_NE(e.find("glDrawPixels: array pixels"), std::string::npos) << e;
  // An unknown source.
  p = good;
  std::uint32_t source = 7;
  std::memcpy(p.data() + 24, &source, 4);
  e = decode(p, rec);
  EXPECT_NE(e.find("unknown pixel source 7"), std::string::npos) << e;
  EXPECT_EQ(rec.calls, 0);
  // Truncated in the buffer operand.
  auto pbo = packed([&](packer::Packer& pk) {
    pixels::Source b{nullptr, true, 8, &unpack};
    pixels::pack_glDrawPixels(pk, b, 4, 4, kRGBA, kUByte);
  });
  std::uint32_t len = 40;
  std::memcpy(pbo.data() + 4, &len, 4);
  pbo.resize(40);
  e = decode(pbo, rec);
  EXPECT_NE(e.find("glDrawPixels: command ends before an operand"), std::string::npos) << e;
}

}  // namespace
}  // namespace tessera::codec_test

namespace tessera::codec_test {
namespace {

// The pack SPU keeps the pixel-store state and answers its queries without a server.
TEST(PixelPackSpu, PixelStoreIsKeptAndAnsweredByThePackSpu) {
  class Host : public SpuHost {
    void enter() override {}
    void leave() override {}
    std::string process_name() const override { return "test"; }
  } host;
  std::vector<ChainEntry> entries{{"pack", {{"server", "null:"}}}};
  std::string error;
  auto chain = Chain::load(entries, TESSERA_SPU_DIR, host, &error);
  ASSERT_TRUE(chain) << error;
  const DispatchTable& t = chain->head();
  GLint v = -1;
  t.glGetIntegerv(pixels::kUnpackAlignment, &v);
  EXPECT_EQ(v, 4);
  t.glPixelStorei(pixels::kUnpackAlignment, 1);
  t.glPixelStoref(pixels::kPackRowLength, 9.6f);
  t.glPixelStorei(pixels::kUnpackAlignment, 3);  // invalid: GL's error, the value stays
  t.glGetIntegerv(pixels::kUnpackAlignment, &v);
  EXPECT_EQ(v, 1);
  GLfloat f = 0;
  t.glGetFloatv(pixels::kPackRowLength, &f);
  EXPECT_EQ(f, 10.0f);
  t.glPushClientAttrib(pixels::kClientPixelStoreBit);
  t.glPixelStorei(pixels::kUnpackAlignment, 8);
  t.glBindBuffer(pixels::kPixelUnpackBuffer, 5);
  t.glGetIntegerv(pixels::kPixelUnpackBufferBinding, &v);
  EXPECT_EQ(v, 5);
  t.glPopClientAttrib();
  t.glGetIntegerv(pixels::kUnpackAlignment, &v);
  EXPECT_EQ(v, 1);
  t.glGetIntegerv(pixels::kPixelUnpackBufferBinding, &v);
  EXPECT_EQ(v, 0);
  GLboolean b = 1;
  t.glGetBooleanv(pixels::kPackSwapBytes, &b);
  EXPECT_EQ(b, 0);
  // Other queries still go to the server (here none: zero).
  GLint vp[4] = {1, 1, 1, 1};
  t.glGetIntegerv(0x0BA2 /* GL_VIEWPORT */, vp);
  EXPECT_EQ(vp[0], 0);
  // A read with no server leaves zeros laid out per the pack state, padding untouched.
  t.glPixelStorei(pixels::kPackRowLength, 0);
  t.glPixelStorei(pixels::kPackAlignment, 4);
  std::vector<unsigned char> out(16 + 15, 0xEE);
  t.glReadPixels(0, 0, 5, 2, kRGB, kUByte, out.data());
  EXPECT_EQ(out[0], 0);
  EXPECT_EQ(out[15], 0xEE);
  EXPECT_EQ(out[16], 0);
  chain->shutdown();
}

}  // namespace
}  // namespace tessera::codec_test
