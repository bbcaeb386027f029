#pragma once

// Pixel transfer through the stream (docs/wire-format.md, "Pixel transfer"). Images travel
// tightly packed (alignment 1, no row length, no skips, native byte order, bitmaps MSB
// first) with the program's pixel-store state already applied on the client, so the server
// never needs that state. The size rules here are shared by the encoder and the decoder so
// both compute every length the same way.

#include <cstdint>
#include <optional>

#include "tessera/dispatch/command_info.h"
#include "tessera/gl_types.h"
#include "tessera/packer/packer.h"

namespace tessera::pixels {

// The GL tokens this code needs (no system GL header is included anywhere).
inline constexpr GLenum kUnpackSwapBytes = 0x0CF0, kUnpackLsbFirst = 0x0CF1,
                        kUnpackRowLength = 0x0CF2, kUnpackSkipRows = 0x0CF3,
                        kUnpackSkipPixels = 0x0CF4, kUnpackAlignment = 0x0CF5,
                        kUnpackSkipImages = 0x806D, kUnpackImageHeight = 0x806E;
inline constexpr GLenum kPackSwapBytes = 0x0D00, kPackLsbFirst = 0x0D01, kPackRowLength = 0x0D02,
                        kPackSkipRows = 0x0D03, kPackSkipPixels = 0x0D04, kPackAlignment = 0x0D05,
                        kPackSkipImages = 0x806B, kPackImageHeight = 0x806C;
inline constexpr GLenum kPixelPackBuffer = 0x88EB, kPixelUnpackBuffer = 0x88EC,
                        kPixelPackBufferBinding = 0x88ED, kPixelUnpackBufferBinding = 0x88EF;
inline constexpr GLenum kBitmap = 0x1A00, kColorIndex = 0x1900;
inline constexpr GLbitfield kClientPixelStoreBit = 0x1;

// One direction of the pixel-store state (GL_UNPACK_* or GL_PACK_*), with GL's defaults.
struct PixelStore {
  GLint alignment = 4;
  GLint row_length = 0;
  GLint image_height = 0;
  GLint skip_pixels = 0;
  GLint skip_rows = 0;
  GLint skip_images = 0;
  GLint swap_bytes = 0;
  GLint lsb_first = 0;
  bool operator==(const PixelStore&) const = default;
};

// The store a tightly packed image is laid out with.
inline constexpr PixelStore kTight{1, 0, 0, 0, 0, 0, 0, 0};

// How one pixel of format/type is stored in client memory.
struct PixelGroup {
  std::uint32_t bytes = 0;      // bytes of one pixel (0 for GL_BITMAP: one bit)
  std::uint32_t swap_unit = 1;  // element size GL_*_SWAP_BYTES reverses
  bool bitmap = false;
};

// Components of a pixel format, 0 if unknown.
std::uint32_t format_components(GLenum format);
// The pixel of format/type, or nothing for a format or type this code does not know.
std::optional<PixelGroup> pixel_group(GLenum format, GLenum type);

// Where an image of width x height x depth lies in memory under a pixel-store state.
// `dims` is 1, 2 or 3: image height and skip images apply only to 3D images (as in GL).
// Byte counts are codec::kTooBig when over the limit or on overflow.
struct Layout {
  std::uint64_t row_bytes = 0;     // bytes of pixel data in one row (bitmaps: rounded up)
  std::uint64_t row_stride = 0;    // from one row to the next
  std::uint64_t image_stride = 0;  // from one image to the next
  std::uint64_t skip_bytes = 0;    // to the first pixel (bitmaps: to its byte)
  std::uint32_t skip_bits = 0;     // bitmaps: the first pixel's bit within that byte
  std::uint64_t extent = 0;        // bytes from the start that the image touches
};
Layout layout(const PixelGroup& g, const PixelStore& s, GLsizei width, GLsizei height,
              GLsizei depth, int dims);

// Bytes of the image tightly packed; nothing for an unknown format/type; codec::kTooBig
// when too large.
std::optional<std::uint64_t> tight_bytes(GLenum format, GLenum type, GLsizei width, GLsizei height,
                                         GLsizei depth);

// Copies an image laid out per `s` at `src` into `dst` tightly packed, byte-swapping as
// `s` says. dst holds tight_bytes(...) bytes.
void gather(const PixelGroup& g, const PixelStore& s, GLsizei width, GLsizei height, GLsizei depth,
            int dims, const void* src, void* dst);
// The reverse: writes the tight image `src` into `dst` laid out per `s`. Bytes of `dst`
// between rows (alignment padding, row length) are left as they were, as GL does.
void scatter(const PixelGroup& g, const PixelStore& s, GLsizei width, GLsizei height, GLsizei depth,
             int dims, const void* src, void* dst);

// Where the pixels of one call come from: client memory (data) or, when a pixel buffer is
// bound, an offset into it (laid out per `store`, which then travels with the call).
struct Source {
  const void* data = nullptr;
  bool buffer = false;
  std::uint64_t offset = 0;
  const PixelStore* store = nullptr;
};
inline constexpr std::uint32_t kSourceClient = 0, kSourceBuffer = 1;

// Wire bytes of a pixel operand (docs/wire-format.md), an upper bound for Packer::begin.
std::uint64_t operand_bytes(const Source& src, std::optional<std::uint64_t> tight);

// The encoders. `unpack` is the program's unpack state; `src.buffer` says a pixel unpack
// buffer is bound (then the pointer is an offset). They return false when the format/type
// is unknown: the call then went with no data, and the server lets GL judge it.
bool pack_glTexImage1D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                       GLint internalformat, GLsizei width, GLint border, GLenum format,
                       GLenum type);
bool pack_glTexImage2D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                       GLint internalformat, GLsizei width, GLsizei height, GLint border,
                       GLenum format, GLenum type);
bool pack_glTexImage3D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                       GLint internalformat, GLsizei width, GLsizei height, GLsizei depth,
                       GLint border, GLenum format, GLenum type);
bool pack_glTexSubImage1D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                          GLint xoffset, GLsizei width, GLenum format, GLenum type);
bool pack_glTexSubImage2D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                          GLint xoffset, GLint yoffset, GLsizei width, GLsizei height,
                          GLenum format, GLenum type);
bool pack_glTexSubImage3D(packer::Packer& pk, const Source& src, GLenum target, GLint level,
                          GLint xoffset, GLint yoffset, GLint zoffset, GLsizei width,
                          GLsizei height, GLsizei depth, GLenum format, GLenum type);
bool pack_glDrawPixels(packer::Packer& pk, const Source& src, GLsizei width, GLsizei height,
                       GLenum format, GLenum type);
void pack_glBitmap(packer::Packer& pk, const Source& src, GLsizei width, GLsizei height,
                   GLfloat xorig, GLfloat yorig, GLfloat xmove, GLfloat ymove);
void pack_glPolygonStipple(packer::Packer& pk, const Source& src);
// Reads: with `dst.buffer` the pixels go into the bound pack buffer and nothing comes back
// (request_id is then ignored); otherwise the server replies with the tight image.
void pack_glReadPixels(packer::Packer& pk, std::uint64_t request_id, const Source& dst, GLint x,
                       GLint y, GLsizei width, GLsizei height, GLenum format, GLenum type);
void pack_glGetPolygonStipple(packer::Packer& pk, std::uint64_t request_id, const Source& dst);
// The texture's size is the server's to know: its reply starts with width, height and depth,
// then the tight image.
void pack_glGetTexImage(packer::Packer& pk, std::uint64_t request_id, const Source& dst,
                        GLenum target, GLint level, GLenum format, GLenum type);

}  // namespace tessera::pixels
