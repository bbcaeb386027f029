// crwall: assembles the servers' tile images of one frame into the wall image.
//
//   crwall (--config CONFIG | --tiles SPEC [--mural WxH]) [--dir DIR] [--prefix P]
//          (--frame N | --last) --out WALL.png
//
// Exit status 0 on success, 1 when a tile image is missing or has the wrong size (the message
// names the file), 2 on a bad argument or configuration.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tessera/config/config.h"
#include "wall.h"

namespace {

const char* kUsage =
    "usage: crwall (--config CONFIG | --tiles SPEC [--mural WxH]) [--dir DIR] [--prefix P]\n"
    "              (--frame N | --last) --out WALL.png\n"
    "  --config CONFIG  take the tiles, and each server's frame_dir and frame_prefix, from a\n"
    "                   configuration file (docs/config.md)\n"
    "  --tiles SPEC     the tiles as tilesort.tiles spells them: S:X,Y,W,H;... in tile order\n"
    "  --mural WxH      the wall's size (default: the tiles' bounding box)\n"
    "  --dir DIR        where the tile images are (needed with --tiles; with --config it\n"
    "                   replaces the servers' frame_dir)\n"
    "  --prefix P       the frame file prefix (default: the config's, else \"frame\")\n"
    "  --frame N        the swap number to assemble; --last: the highest one written\n"
    "  --out WALL.png   the wall image to write\n";

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr, "crwall: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, tiles, mural, dir, prefix, out;
  long frame = -2;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--config") {
      config_path = value();
    } else if (a == "--tiles") {
      tiles = value();
    } else if (a == "--mural") {
      mural = value();
    } else if (a == "--dir") {
      dir = value();
    } else if (a == "--prefix") {
      prefix = value();
    } else if (a == "--frame") {
      std::string v = value();
      char* end = nullptr;
      frame = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || frame < 0 || frame > 999999)
        usage("--frame wants a swap number 0..999999, got '" + v + "'");
    } else if (a == "--last") {
      frame = -1;
    } else if (a == "--out") {
      out = value();
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else {
      usage("unknown argument '" + a + "'");
    }
  }
  if (config_path.empty() == tiles.empty()) usage("give either --config or --tiles");
  if (!config_path.empty() && !mural.empty()) usage("--mural goes with --tiles, not --config");
  if (frame == -2) usage("say which frame: --frame N or --last");
  if (out.empty()) usage("--out WALL.png is missing");

  tessera::wall::Layout layout;
  std::string error;
  if (!tiles.empty()) {
    if (dir.empty()) usage("--tiles needs --dir");
    if (!tessera::wall::parse_tiles(tiles, mural, dir, prefix.empty() ? "frame" : prefix, &layout,
                                    &error)) {
      std::fprintf(stderr, "crwall: %s\n", error.c_str());
      return 2;
    }
  } else {
    tessera::config::Config config;
    tessera::config::LoadOptions options;
    // The layout is all that matters here; the SPU modules need not be present.
    options.check_spus = false;
    if (!tessera::config::load(config_path, options, &config, &error) ||
        !tessera::wall::from_config(config, dir, prefix, &layout, &error)) {
      std::fprintf(stderr, "crwall: %s\n", error.c_str());
      return 2;
    }
  }
  tessera::png::Image wall;
  long used = 0;
  if (!tessera::wall::assemble(layout, frame, &wall, &used, &error)) {
    std::fprintf(stderr, "crwall: %s\n", error.c_str());
    return 1;
  }
  if (!tessera::png::write(out, wall, tessera::png::Channels::kRgb, &error)) {
    std::fprintf(stderr, "crwall: cannot write %s\n", error.c_str());
    return 2;
  }
  if (layout.tiles.empty()) {
    std::printf("crwall: frame %ld, %ux%u, window 1 -> %s\n", used, wall.width, wall.height,
                out.c_str());
  } else {
    std::printf("crwall: frame %ld, %ux%u, %zu tiles -> %s\n", used, wall.width, wall.height,
                layout.tiles.size(), out.c_str());
  }
  return 0;
}
