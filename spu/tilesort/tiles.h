#pragma once

// A wall's layout: the mural (the big virtual display) and its tiles, each shown by one
// server connection. Tiles are given with the origin at the mural's top-left corner (as walls
// are described); GL's window coordinates start at the bottom-left, so each tile also knows
// its bottom edge in GL terms.

#include <string>
#include <vector>

namespace tessera::tilesort {

struct Rect {
  int x = 0, y = 0, width = 0, height = 0;  // GL convention: x, y is the lower-left corner
  bool empty() const { return width <= 0 || height <= 0; }
  Rect intersect(const Rect& o) const;
};

struct Tile {
  int server = 0;                           // index into the servers option
  int x = 0, y = 0, width = 0, height = 0;  // mural pixels, origin top-left, y down
  Rect gl;  // the same rectangle in GL window coordinates of the mural
};

class Layout {
 public:
  // `tiles`: "S:X,Y,W,H" entries separated by '/', ';' or white space, or "grid:CxR" for
  // C columns and R rows that split the program's window evenly whatever its size (tile i
  // on server i modulo the server count; the mural is then the window). `mural`: "WxH" or
  // empty for the bounding box of the tiles. Errors name the entry and what is allowed.
  bool parse(const std::string& tiles, const std::string& mural, int server_count,
             std::string* error);
  bool follows_window() const { return cols_ > 0 || follow_; }
  // Fixed tiles that follow the window too: each keeps its share of the mural.
  void follow_window() { follow_ = true; }
  // The tiles for a window of this size (a grid's, or fixed tiles scaled from the mural's
  // size to it); nothing for fixed tiles that do not follow the window.
  void fit(int width, int height);
  std::size_t tile_count() const { return tiles_.size(); }
  int mural_width() const { return mural_w_; }
  int mural_height() const { return mural_h_; }
  const std::vector<Tile>& tiles() const { return tiles_; }

  // Tiles a mural rectangle (GL coordinates) touches, as a bit per tile. `grid` picks the
  // uniform-grid lookup instead of testing every tile; both give the same answer.
  std::vector<bool> touched(const Rect& r, bool grid) const;

  // The count glBarrierCreateCR(name, count) must carry on tile `tile`'s connection: each
  // of the `count` ranks reaches the barrier once per connection, and a server has one
  // connection per tile of this program it shows. 0 (every client) stays 0.
  unsigned int barrier_count(std::size_t tile, unsigned int count) const;

 private:
  void build_grid();
  void finish();
  int mural_w_ = 0, mural_h_ = 0;
  int cols_ = 0, rows_ = 0, servers_ = 1;
  bool follow_ = false;
  std::vector<Tile> given_;  // fixed tiles as given, on the mural
  int given_w_ = 0, given_h_ = 0;
  std::vector<Tile> tiles_;
  // The uniform grid: cell edges are the distinct tile edges, each cell lists its tiles.
  std::vector<int> xs_, ys_;
  std::vector<std::vector<int>> cells_;
};

}  // namespace tessera::tilesort
