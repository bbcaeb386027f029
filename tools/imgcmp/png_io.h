// Reading and writing 8-bit PNG images, shared by the image tools (crimgcmp, wall assembly)
// and the test programs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tessera::png {

// An 8-bit RGBA image, rows top to bottom. Every PNG is converted to this on read so tools
// compare and assemble pictures without caring whether the writer used RGB, RGBA, grey or a
// palette.
struct Image {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4 bytes

  Image() = default;
  Image(uint32_t w, uint32_t h) : width(w), height(h), rgba(size_t{w} * h * 4, 0) {}

  uint8_t* pixel(uint32_t x, uint32_t y) { return &rgba[(size_t{y} * width + x) * 4]; }
  const uint8_t* pixel(uint32_t x, uint32_t y) const { return &rgba[(size_t{y} * width + x) * 4]; }

  // OpenGL reads pixels bottom row first; PNG stores the top row first.
  void flip_vertical();
};

// Returns false and sets *error (if given) when the file is missing or not a PNG.
bool read(const std::string& path, Image* out, std::string* error = nullptr);

enum class Channels { kRgb, kRgba };

// kRgb drops alpha: what tests compare is the colour, and a window's alpha channel depends
// on the visual the program happened to get.
bool write(const std::string& path, const Image& image, Channels channels = Channels::kRgb,
           std::string* error = nullptr);

}  // namespace tessera::png
