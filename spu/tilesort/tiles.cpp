#include "tiles.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <sstream>

namespace tessera::tilesort {

Rect Rect::intersect(const Rect& o) const {
  int x0 = std::max(x, o.x), y0 = std::max(y, o.y);
  int x1 = std::min(x + width, o.x + o.width), y1 = std::min(y + height, o.y + o.height);
  return Rect{x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

bool Layout::parse(const std::string& spec, const std::string& mural, int server_count,
                   std::string* error) {
  tiles_.clear();
  if (spec.rfind("grid:", 0) == 0) {
    char extra = 0;
    if (std::sscanf(spec.c_str() + 5, "%dx%d%c", &cols_, &rows_, &extra) != 2 || cols_ < 1 ||
        rows_ < 1 || cols_ * rows_ > 1024) {
      *error = "tiles '" + spec + "': grid:COLUMNSxROWS wants two numbers from 1 up";
      return false;
    }
    if (!mural.empty()) {
      *error = "a grid of tiles follows the window: give no mural (got '" + mural + "')";
      return false;
    }
    servers_ = server_count;
    fit(cols_, rows_);  // placeholder sizes until the window is known
    return true;
  }
  std::string text = spec;
  for (char& c : text)
    if (c == '/' || c == ';') c = ' ';
  std::istringstream in(text);
  std::string entry;
  while (in >> entry) {
    Tile t;
    char extra = 0;
    if (std::sscanf(entry.c_str(), "%d:%d,%d,%d,%d%c", &t.server, &t.x, &t.y, &t.width, &t.height,
                    &extra) != 5) {
      *error = "tile '" + entry + "' is not SERVER:X,Y,WIDTH,HEIGHT";
      return false;
    }
    if (t.server < 0 || t.server >= server_count) {
      *error = "tile '" + entry + "' names server " + std::to_string(t.server) + "; there are " +
               std::to_string(server_count) + " (0.." + std::to_string(server_count - 1) + ")";
      return false;
    }
    if (t.x < 0 || t.y < 0 || t.width <= 0 || t.height <= 0 || t.width > 16384 ||
        t.height > 16384) {
      *error = "tile '" + entry + "': the corner must be >= 0 and the size 1..16384";
      return false;
    }
    tiles_.push_back(t);
  }
  if (tiles_.empty()) {
    *error = "no tiles given (tiles=\"SERVER:X,Y,WIDTH,HEIGHT/...\")";
    return false;
  }
  int bw = 0, bh = 0;
  for (const Tile& t : tiles_) {
    bw = std::max(bw, t.x + t.width);
    bh = std::max(bh, t.y + t.height);
  }
  if (mural.empty()) {
    mural_w_ = bw;
    mural_h_ = bh;
  } else {
    char extra = 0;
    if (std::sscanf(mural.c_str(), "%dx%d%c", &mural_w_, &mural_h_, &extra) != 2 || mural_w_ <= 0 ||
        mural_h_ <= 0) {
      *error = "mural '" + mural + "' is not WIDTHxHEIGHT";
      return false;
    }
    if (bw > mural_w_ || bh > mural_h_) {
      *error = "the tiles reach " + std::to_string(bw) + "x" + std::to_string(bh) +
               ", outside the mural " + mural;
      return false;
    }
  }
  for (std::size_t i = 0; i < tiles_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const Tile &a = tiles_[j], &b = tiles_[i];
      Rect ra{a.x, a.y, a.width, a.height}, rb{b.x, b.y, b.width, b.height};
      if (!ra.intersect(rb).empty()) {
        *error = "tiles " + std::to_string(j) + " and " + std::to_string(i) + " overlap";
        return false;
      }
    }
  }
  finish();
  return true;
}

void Layout::fit(int width, int height) {
  if (follow_ && !cols_) {
    if (given_.empty()) {
      given_ = tiles_;
      given_w_ = mural_w_;
      given_h_ = mural_h_;
    }
    width = std::max(width, 1);
    height = std::max(height, 1);
    // Edges are scaled, not sizes, so that neighbouring tiles still meet exactly.
    auto sx = [&](int v) { return int((long long)v * width / given_w_); };
    auto sy = [&](int v) { return int((long long)v * height / given_h_); };
    tiles_ = given_;
    for (Tile& t : tiles_) {
      int x1 = sx(t.x + t.width), y1 = sy(t.y + t.height);
      t.x = sx(t.x);
      t.y = sy(t.y);
      t.width = std::max(1, x1 - t.x);
      t.height = std::max(1, y1 - t.y);
    }
    mural_w_ = width;
    mural_h_ = height;
    finish();
    return;
  }
  if (!cols_) return;
  width = std::max(width, cols_);
  height = std::max(height, rows_);
  tiles_.clear();
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      Tile t;
      t.server = (r * cols_ + c) % servers_;
      t.x = c * width / cols_;
      t.y = r * height / rows_;
      t.width = (c + 1) * width / cols_ - t.x;
      t.height = (r + 1) * height / rows_ - t.y;
      tiles_.push_back(t);
    }
  }
  mural_w_ = width;
  mural_h_ = height;
  finish();
}

void Layout::finish() {
  for (std::size_t i = 0; i < tiles_.size(); ++i) {
    Tile& t = tiles_[i];
    t.gl = Rect{t.x, mural_h_ - t.y - t.height, t.width, t.height};
  }
  build_grid();
}

void Layout::build_grid() {
  xs_.clear();
  ys_.clear();
  for (const Tile& t : tiles_) {
    xs_.push_back(t.gl.x);
    xs_.push_back(t.gl.x + t.gl.width);
    ys_.push_back(t.gl.y);
    ys_.push_back(t.gl.y + t.gl.height);
  }
  xs_.push_back(0);
  xs_.push_back(mural_w_);
  ys_.push_back(0);
  ys_.push_back(mural_h_);
  for (auto* v : {&xs_, &ys_}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  std::size_t nx = xs_.size() - 1, ny = ys_.size() - 1;
  cells_.assign(nx * ny, {});
  for (std::size_t cy = 0; cy < ny; ++cy) {
    for (std::size_t cx = 0; cx < nx; ++cx) {
      Rect cell{xs_[cx], ys_[cy], xs_[cx + 1] - xs_[cx], ys_[cy + 1] - ys_[cy]};
      for (std::size_t t = 0; t < tiles_.size(); ++t)
        if (!tiles_[t].gl.intersect(cell).empty()) cells_[cy * nx + cx].push_back(int(t));
    }
  }
}

std::vector<bool> Layout::touched(const Rect& r, bool grid) const {
  std::vector<bool> hit(tiles_.size(), false);
  if (r.empty()) return hit;
  if (!grid) {
    for (std::size_t t = 0; t < tiles_.size(); ++t) hit[t] = !tiles_[t].gl.intersect(r).empty();
    return hit;
  }
  // Cells whose span meets [lo, hi): the first edge above lo, the first edge at or above hi.
  auto span = [](const std::vector<int>& edges, int lo, int hi, std::size_t* a, std::size_t* b) {
    auto first = std::upper_bound(edges.begin(), edges.end(), lo);
    auto last = std::lower_bound(edges.begin(), edges.end(), hi);
    *a = first == edges.begin() ? 0 : std::size_t(first - edges.begin() - 1);
    *b = std::min<std::size_t>(std::size_t(last - edges.begin()), edges.size() - 1);
  };
  std::size_t x0, x1, y0, y1;
  span(xs_, r.x, r.x + r.width, &x0, &x1);
  span(ys_, r.y, r.y + r.height, &y0, &y1);
  std::size_t nx = xs_.size() - 1;
  for (std::size_t cy = y0; cy < y1; ++cy)
    for (std::size_t cx = x0; cx < x1; ++cx)
      for (int t : cells_[cy * nx + cx]) hit[std::size_t(t)] = true;
  return hit;
}

unsigned int Layout::barrier_count(std::size_t tile, unsigned int count) const {
  if (count == 0 || tile >= tiles_.size()) return count;
  std::uint64_t same = 0;
  for (const Tile& t : tiles_)
    if (t.server == tiles_[tile].server) ++same;
  return unsigned(std::min<std::uint64_t>(std::uint64_t(count) * same, 0xffffffffu));
}

}  // namespace tessera::tilesort
