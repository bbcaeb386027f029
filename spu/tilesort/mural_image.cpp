#include "mural_image.h"

#include <algorithm>
#include <cstring>

namespace tessera::tilesort {

void MuralImage::reset(int width, int height) {
  width_ = std::max(0, width);
  height_ = std::max(0, height);
  rgba_.assign(std::size_t(width_) * std::size_t(height_) * 4, 0);
}

void MuralImage::place(const Tile& t, const std::uint8_t* rgba) {
  const int x0 = std::max(0, t.x), x1 = std::min(width_, t.x + t.width);
  if (x1 <= x0) return;
  for (int y = std::max(0, t.y); y < std::min(height_, t.y + t.height); ++y) {
    const std::uint8_t* src =
        rgba + (std::size_t(y - t.y) * std::size_t(t.width) + std::size_t(x0 - t.x)) * 4;
    std::memcpy(&rgba_[(std::size_t(y) * std::size_t(width_) + std::size_t(x0)) * 4], src,
                std::size_t(x1 - x0) * 4);
  }
}

}  // namespace tessera::tilesort
