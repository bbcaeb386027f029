#pragma once

// Assembling a wall image: the tile images the servers' render SPUs wrote for one frame,
// each put at its place in the mural. Used by crwall and by crlaunch --out.

#include <string>
#include <vector>

#include "png_io.h"
#include "tessera/config/config.h"

namespace tessera::wall {

struct TilePlace {
  int x = 0, y = 0, width = 0, height = 0;  // mural pixels, origin top-left, y down
  std::string dir;                          // where its images are
  std::string prefix = "frame";             // render.frame_prefix of its server
};

// What one frame of the wall is made of. Without tiles (one server, no mural) the wall is
// window 1 of that server: `<prefix>-w1-NNNNNN.png`, whatever its size.
struct Layout {
  int width = 0, height = 0;
  std::vector<TilePlace> tiles;  // tile T is tiles[T]
  std::string window_dir, window_prefix = "frame";
};

// "S:X,Y,W,H;..." as tilesort.tiles (separated by ';', '/' or blanks), and "WxH" (empty:
// the tiles' bounding box).
bool parse_tiles(const std::string& spec, const std::string& mural, const std::string& dir,
                 const std::string& prefix, Layout* out, std::string* error);
// Tiles and frame folders of a configuration; `dir` and `prefix`, when not empty, replace
// what the servers say.
bool from_config(const config::Config& c, const std::string& dir, const std::string& prefix,
                 Layout* out, std::string* error);

// "<dir>/<prefix>-tile<T>-<NNNNNN>.png", as the render SPU names a tile's frames.
std::string tile_file(const TilePlace& t, int tile, long frame);

// Assembles frame `frame` (or, when `frame` < 0, the highest frame number any tile has).
// Pixels no tile covers are black. A missing or wrongly sized tile image is an error that
// names the file. `*frame_used` says which frame it was.
bool assemble(const Layout& layout, long frame, png::Image* out, long* frame_used,
              std::string* error);

}  // namespace tessera::wall
