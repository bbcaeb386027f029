#include "wall.h"

#include <dirent.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "tessera/text.h"

namespace tessera::wall {
namespace {

bool parse_int(const std::string& s, int lo, int hi, int* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  long v = std::strtol(s.c_str(), &end, 10);
  if (*end || v < lo || v > hi) return false;
  *out = static_cast<int>(v);
  return true;
}

// Frame numbers of the files "<prefix>-<kind><id>-NNNNNN.png" in `dir`.
std::vector<long> frames_in(const std::string& dir, const std::string& stem) {
  std::vector<long> out;
  DIR* d = opendir(dir.c_str());
  if (!d) return out;
  while (dirent* e = readdir(d)) {
    std::string f = e->d_name;
    // stem + "-" + 6 digits + ".png"
    if (f.size() != stem.size() + 11 || f.compare(0, stem.size(), stem) != 0 ||
        f[stem.size()] != '-' || f.compare(f.size() - 4, 4, ".png") != 0)
      continue;
    std::string digits = f.substr(stem.size() + 1, 6);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    out.push_back(std::strtol(digits.c_str(), nullptr, 10));
  }
  closedir(d);
  return out;
}

std::string numbered(const std::string& dir, const std::string& stem, long frame) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%06ld", frame);
  return dir + "/" + stem + "-" + digits + ".png";
}

std::string tile_stem(const TilePlace& t, int tile) {
  return t.prefix + "-tile" + std::to_string(tile);
}

}  // namespace

std::string tile_file(const TilePlace& t, int tile, long frame) {
  return numbered(t.dir, tile_stem(t, tile), frame);
}

bool parse_tiles(const std::string& spec, const std::string& mural, const std::string& dir,
                 const std::string& prefix, Layout* out, std::string* error) {
  *out = Layout{};
  int right = 0, bottom = 0;
  // Separators as tilesort takes them: ';', '/' or blanks.
  std::string items = spec;
  for (char& c : items) {
    if (c == '/' || c == ' ' || c == '\t' || c == '\n') c = ';';
  }
  for (const std::string& item : split(items, ';')) {
    // S:X,Y,W,H (S, the server, does not matter here: tiles are named by their index).
    std::size_t colon = item.find(':');
    std::vector<std::string> n =
        split(colon == std::string::npos ? "" : item.substr(colon + 1), ',');
    TilePlace t;
    int server = 0;
    if (colon == std::string::npos ||
        !parse_int(trim(item.substr(0, colon)), 0, 1 << 20, &server) || n.size() != 4 ||
        !parse_int(n[0], 0, 1 << 20, &t.x) || !parse_int(n[1], 0, 1 << 20, &t.y) ||
        !parse_int(n[2], 1, 16384, &t.width) || !parse_int(n[3], 1, 16384, &t.height)) {
      *error = "--tiles: '" + item +
               "' is not S:X,Y,W,H (server index, then the tile's corner "
               "and size in mural pixels)";
      return false;
    }
    t.dir = dir;
    t.prefix = prefix;
    right = std::max(right, t.x + t.width);
    bottom = std::max(bottom, t.y + t.height);
    out->tiles.push_back(t);
  }
  if (out->tiles.empty()) {
    *error = "--tiles: no tiles in '" + spec + "'";
    return false;
  }
  out->width = right;
  out->height = bottom;
  if (!mural.empty()) {
    std::size_t x = mural.find('x');
    if (x == std::string::npos || !parse_int(mural.substr(0, x), 1, 1 << 20, &out->width) ||
        !parse_int(mural.substr(x + 1), 1, 1 << 20, &out->height)) {
      *error = "--mural: '" + mural + "' is not WxH";
      return false;
    }
    if (right > out->width || bottom > out->height) {
      *error = "--mural " + mural + " is smaller than the tiles (" + std::to_string(right) + "x" +
               std::to_string(bottom) + ")";
      return false;
    }
  }
  return true;
}

bool from_config(const config::Config& c, const std::string& dir, const std::string& prefix,
                 Layout* out, std::string* error) {
  *out = Layout{};
  auto dir_of = [&](const config::Server& s) -> std::string {
    if (!dir.empty()) return dir;
    return s.frame_dir;
  };
  if (!c.is_wall()) {
    if (c.servers.size() != 1) {
      *error = c.path + ": has no servers, so no frames to assemble";
      return false;
    }
    const config::Server& s = c.servers[0];
    out->window_dir = dir_of(s);
    out->window_prefix = prefix.empty() ? s.frame_prefix : prefix;
    if (out->window_dir.empty()) {
      *error = c.path + ": server '" + s.name + "' writes no frames (no frame_dir); say --dir";
      return false;
    }
    return true;
  }
  out->width = c.mural.width;
  out->height = c.mural.height;
  for (const config::Tile& t : c.mural.tiles) {
    const config::Server& s = c.servers[t.server];
    TilePlace p;
    p.x = t.x;
    p.y = t.y;
    p.width = t.width;
    p.height = t.height;
    p.dir = dir_of(s);
    p.prefix = prefix.empty() ? s.frame_prefix : prefix;
    if (p.dir.empty()) {
      *error = c.path + ": server '" + s.name + "' writes no frames (no frame_dir); say --dir";
      return false;
    }
    out->tiles.push_back(p);
  }
  return true;
}

namespace {

bool fits(const Layout& l, const std::vector<png::Image>& images) {
  for (std::size_t t = 0; t < l.tiles.size(); ++t)
    if (int(images[t].width) != l.tiles[t].width || int(images[t].height) != l.tiles[t].height)
      return false;
  return true;
}

// The layout scaled to a mural of width x height, edges as tilesort's Layout::fit makes them.
Layout scaled(const Layout& l, int width, int height) {
  Layout out = l;
  auto sx = [&](int v) { return int(static_cast<long long>(v) * width / l.width); };
  auto sy = [&](int v) { return int(static_cast<long long>(v) * height / l.height); };
  for (TilePlace& t : out.tiles) {
    int x1 = sx(t.x + t.width), y1 = sy(t.y + t.height);
    t.x = sx(t.x);
    t.y = sy(t.y);
    t.width = std::max(1, x1 - t.x);
    t.height = std::max(1, y1 - t.y);
  }
  out.width = width;
  out.height = height;
  return out;
}

// Finds the window size the tiles were fitted to: near what tile 0's image says.
bool follow_window(const Layout& l, const std::vector<png::Image>& images, Layout* out) {
  if (l.tiles.empty() || l.tiles[0].width <= 0 || l.tiles[0].height <= 0) return false;
  int ew = int(static_cast<long long>(images[0].width) * l.width / l.tiles[0].width);
  int eh = int(static_cast<long long>(images[0].height) * l.height / l.tiles[0].height);
  for (int dw = -8; dw <= 8; ++dw) {
    for (int dh = -8; dh <= 8; ++dh) {
      if (ew + dw < 1 || eh + dh < 1) continue;
      Layout candidate = scaled(l, ew + dw, eh + dh);
      if (fits(candidate, images)) {
        *out = candidate;
        return true;
      }
    }
  }
  return false;
}

}  // namespace

bool assemble(const Layout& layout, long frame, png::Image* out, long* frame_used,
              std::string* error) {
  if (layout.tiles.empty()) {
    std::string stem = layout.window_prefix + "-w1";
    if (frame < 0) {
      std::vector<long> f = frames_in(layout.window_dir, stem);
      if (f.empty()) {
        *error = "no frames " + layout.window_dir + "/" + stem + "-NNNNNN.png";
        return false;
      }
      frame = *std::max_element(f.begin(), f.end());
    }
    *frame_used = frame;
    std::string file = numbered(layout.window_dir, stem, frame);
    std::string why;
    if (!png::read(file, out, &why)) {
      *error = "cannot read " + file + ": " + why;
      return false;
    }
    return true;
  }
  if (frame < 0) {
    for (std::size_t t = 0; t < layout.tiles.size(); ++t) {
      for (long f : frames_in(layout.tiles[t].dir, tile_stem(layout.tiles[t], static_cast<int>(t))))
        frame = std::max(frame, f);
    }
    if (frame < 0) {
      *error = "no tile images in " + layout.tiles[0].dir + " (" + layout.tiles[0].prefix +
               "-tile<T>-NNNNNN.png)";
      return false;
    }
  }
  *frame_used = frame;
  std::vector<png::Image> images(layout.tiles.size());
  for (std::size_t t = 0; t < layout.tiles.size(); ++t) {
    std::string file = tile_file(layout.tiles[t], static_cast<int>(t), frame);
    std::string why;
    if (!png::read(file, &images[t], &why)) {
      *error = "tile " + std::to_string(t) + " of frame " + std::to_string(frame) + ": " + why;
      if (why.find(file) == std::string::npos) *error += " (" + file + ")";
      return false;
    }
  }
  Layout placed = layout;
  if (!fits(placed, images)) {
    // tilesort.follow_window: the tiles kept their share of a mural the size of the
    // program's window. Their edges were scaled as tilesort scales them.
    if (!follow_window(layout, images, &placed)) {
      for (std::size_t t = 0; t < layout.tiles.size(); ++t) {
        const TilePlace& p = layout.tiles[t];
        if (int(images[t].width) == p.width && int(images[t].height) == p.height) continue;
        *error = tile_file(p, static_cast<int>(t), frame) + " is " +
                 std::to_string(images[t].width) + "x" + std::to_string(images[t].height) +
                 " but tile " + std::to_string(t) + " is " + std::to_string(p.width) + "x" +
                 std::to_string(p.height) +
                 " (nor do the tiles fit a mural that followed the window)";
        return false;
      }
    }
  }
  *out = png::Image(placed.width, placed.height);
  for (std::size_t i = 3; i < out->rgba.size(); i += 4) out->rgba[i] = 255;
  for (std::size_t t = 0; t < placed.tiles.size(); ++t) {
    const TilePlace& p = placed.tiles[t];
    for (int y = 0; y < p.height; ++y) {
      std::memcpy(out->pixel(p.x, p.y + y), images[t].pixel(0, y), std::size_t(p.width) * 4);
    }
  }
  return true;
}

}  // namespace tessera::wall
