#pragma once

// The wall's picture assembled on the client from its tiles' last frames, to be shown in the
// program's own window (pack/window_show.h).

#include <cstdint>
#include <vector>

#include "tiles.h"

namespace tessera::tilesort {

class MuralImage {
 public:
  // Black, `width` x `height`: where no tile's frame arrives the wall shows nothing.
  void reset(int width, int height);
  // Copies tile `t`'s frame (t.width x t.height RGBA, the top row first) to its place,
  // clipped to the mural.
  void place(const Tile& t, const std::uint8_t* rgba);
  const std::uint8_t* rgba() const { return rgba_.data(); }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<std::uint8_t> rgba_;
};

}  // namespace tessera::tilesort
