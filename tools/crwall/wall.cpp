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
  *out = png::Image(layout.width, layout.height);
  for (std::size_t i = 3; i < out->rgba.size(); i += 4) out->rgba[i] = 255;
  for (std::size_t t = 0; t < layout.tiles.size(); ++t) {
    const TilePlace& p = layout.tiles[t];
    std::string file = tile_file(p, static_cast<int>(t), frame);
    png::Image img;
    std::string why;
    if (!png::read(file, &img, &why)) {
      *error = "tile " + std::to_string(t) + " of frame " + std::to_string(frame) + ": " + why;
      if (why.find(file) == std::string::npos) *error += " (" + file + ")";
      return false;
    }
    if (static_cast<int>(img.width) != p.width || static_cast<int>(img.height) != p.height) {
      *error = file + " is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
               " but tile " + std::to_string(t) + " is " + std::to_string(p.width) + "x" +
               std::to_string(p.height);
      return false;
    }
    for (int y = 0; y < p.height; ++y) {
      std::memcpy(out->pixel(p.x, p.y + y), img.pixel(0, y), std::size_t(p.width) * 4);
    }
  }
  return true;
}

}  // namespace tessera::wall
