#pragma once

// Mesa 22.3 draws a colour-index glDrawPixels wrongly when the window clips the image (or
// with UNPACK_SKIP_PIXELS): clipped on the left or at the bottom the visible part comes out
// shifted, clipped on the right or at the top it comes out as garbage or not at all. On a
// wall that is every such image that crosses a tile edge. So the render SPU clips those
// images itself: it keeps the visible part, moves the raster position onto it with an empty
// glBitmap, draws it, and moves back.

#include "tessera/dispatch_table.h"

namespace tessera::render {

// glDrawPixels through `gl` (the GL implementation's own table, a context current) into a
// window of window_width x window_height (0: not known; then only the left and bottom edges
// clip here).
void draw_pixels(const DispatchTable& gl, int window_width, int window_height, GLsizei width,
                 GLsizei height, GLenum format, GLenum type, const void* pixels);

}  // namespace tessera::render
