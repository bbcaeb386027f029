#include "color_index_clip.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace tessera::render {
namespace {

constexpr GLenum kColorIndex = 0x1900, kUnsignedByte = 0x1401, kBitmap = 0x1A00;
constexpr GLenum kListIndex = 0x0B33, kRenderMode = 0x0C40, kRender = 0x1C00;
constexpr GLenum kRasterValid = 0x0B08, kRasterPosition = 0x0B07;
constexpr GLenum kUnpackBuffer = 0x88EF, kZoomX = 0x0D16, kZoomY = 0x0D17;
constexpr GLenum kDrawFramebuffer = 0x8CA6;
constexpr GLenum kSwapBytes = 0x0CF0, kLsbFirst = 0x0CF1, kRowLength = 0x0CF2, kSkipRows = 0x0CF3,
                 kSkipPixels = 0x0CF4, kAlignment = 0x0CF5;

GLint get(const DispatchTable& gl, GLenum pname) {
  GLint v[4] = {0, 0, 0, 0};
  gl.glGetIntegerv(pname, v);
  return v[0];
}

}  // namespace

void draw_pixels(const DispatchTable& gl, int window_width, int window_height, GLsizei w, GLsizei h,
                 GLenum format, GLenum type, const void* pixels) {
  auto as_given = [&] { gl.glDrawPixels(w, h, format, type, pixels); };
  if (format != kColorIndex || (type != kUnsignedByte && type != kBitmap) || !pixels || w <= 0 ||
      h <= 0)
    return as_given();
  // Only a plain draw of client memory at zoom 1 is clipped here; anything else is left to GL.
  if (get(gl, kListIndex) || get(gl, kUnpackBuffer) || get(gl, kRenderMode) != GLint(kRender) ||
      !get(gl, kRasterValid) || get(gl, kRowLength) || get(gl, kSkipPixels) || get(gl, kSkipRows) ||
      get(gl, kSwapBytes) || get(gl, kDrawFramebuffer))
    return as_given();
  GLfloat zoom[2] = {1, 1}, pos[4] = {0, 0, 0, 0};
  gl.glGetFloatv(kZoomX, &zoom[0]);
  gl.glGetFloatv(kZoomY, &zoom[1]);
  gl.glGetFloatv(kRasterPosition, pos);
  if (zoom[0] != 1 || zoom[1] != 1) return as_given();
  // Image column i covers [x + i, x + i + 1): it is drawn when its centre is inside.
  auto first = [](float p) { return p < 0 ? int(std::ceil(-p - 0.5f)) : 0; };
  auto end = [](float p, int size, int n) {
    if (size <= 0) return n;
    return std::max(0, std::min(n, int(std::ceil(float(size) - p - 0.5f))));
  };
  int x0 = first(pos[0]), y0 = first(pos[1]);
  int x1 = end(pos[0], window_width, w), y1 = end(pos[1], window_height, h);
  if (x0 == 0 && y0 == 0 && x1 == w && y1 == h) return as_given();  // not clipped
  if (x0 >= x1 || y0 >= y1) return;  // nothing of it is in the window
  GLint alignment = get(gl, kAlignment);
  bool lsb = get(gl, kLsbFirst) != 0;
  std::size_t row = type == kBitmap ? std::size_t(w + 7) / 8 : std::size_t(w);
  if (alignment > 1)
    row = (row + std::size_t(alignment) - 1) / std::size_t(alignment) * std::size_t(alignment);
  const GLubyte* src = static_cast<const GLubyte*>(pixels);
  int dx = x0, dy = y0;
  GLsizei cw = x1 - x0, ch = y1 - y0;
  std::vector<GLubyte> sub(std::size_t(cw) * std::size_t(ch));
  for (GLsizei r = 0; r < ch; ++r) {
    const GLubyte* line = src + std::size_t(r + dy) * row;
    for (GLsizei c = 0; c < cw; ++c) {
      std::size_t col = std::size_t(c + dx);
      GLubyte v = type == kBitmap ? GLubyte((line[col / 8] >> (lsb ? col % 8 : 7 - col % 8)) & 1)
                                  : line[col];
      sub[std::size_t(r) * std::size_t(cw) + std::size_t(c)] = v;
    }
  }
  gl.glPixelStorei(kAlignment, 1);
  gl.glBitmap(0, 0, 0, 0, GLfloat(dx), GLfloat(dy), nullptr);
  gl.glDrawPixels(cw, ch, kColorIndex, kUnsignedByte, sub.data());
  gl.glBitmap(0, 0, 0, 0, -GLfloat(dx), -GLfloat(dy), nullptr);
  gl.glPixelStorei(kAlignment, alignment);
}

}  // namespace tessera::render
