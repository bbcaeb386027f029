#include "png_io.h"

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <utility>

namespace tessera::png {

void Image::flip_vertical() {
  const size_t stride = size_t{width} * 4;
  std::vector<uint8_t> row(stride);
  for (uint32_t top = 0, bottom = height ? height - 1 : 0; top < bottom; ++top, --bottom) {
    uint8_t* a = &rgba[top * stride];
    uint8_t* b = &rgba[bottom * stride];
    std::memcpy(row.data(), a, stride);
    std::memcpy(a, b, stride);
    std::memcpy(b, row.data(), stride);
  }
}

namespace {

void set_error(std::string* error, std::string message) {
  if (error) *error = std::move(message);
}

struct ErrorSink {
  char message[256] = "";
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  auto* sink = static_cast<ErrorSink*>(png_get_error_ptr(png));
  std::snprintf(sink->message, sizeof sink->message, "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

// libpng reports errors by longjmp. The two functions that call setjmp hold only trivially
// destructible locals, so the jump never skips a destructor; the caller owns all buffers.
bool read_header(png_structp png, png_infop info, std::FILE* file, uint32_t* width,
                 uint32_t* height) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_read_info(png, info);
  // Everything becomes 8-bit RGBA without gamma or colour-space conversion: the comparison
  // must see the bytes the writer stored.
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  *width = png_get_image_width(png, info);
  *height = png_get_image_height(png, info);
  return png_get_rowbytes(png, info) == size_t{*width} * 4;
}

bool read_rows(png_structp png, png_infop info, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, info);
  return true;
}

}  // namespace

bool read(const std::string& path, Image* out, std::string* error) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) {
    set_error(error, path + ": " + std::strerror(errno));
    return false;
  }
  unsigned char signature[8];
  if (std::fread(signature, 1, sizeof signature, file) != sizeof signature ||
      png_sig_cmp(signature, 0, sizeof signature) != 0) {
    std::fclose(file);
    set_error(error, path + ": not a PNG file");
    return false;
  }
  ErrorSink sink;
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &sink, on_png_error, on_png_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    std::fclose(file);
    set_error(error, path + ": out of memory");
    return false;
  }
  png_set_sig_bytes(png, sizeof signature);
  uint32_t width = 0, height = 0;
  bool ok = read_header(png, info, file, &width, &height);
  Image result;
  if (ok) {
    result = Image(width, height);
    std::vector<png_bytep> rows(height);
    for (uint32_t y = 0; y < height; ++y) rows[y] = result.pixel(0, y);
    ok = read_rows(png, info, rows.data());
  } else if (!sink.message[0]) {
    std::snprintf(sink.message, sizeof sink.message, "unsupported pixel format");
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(file);
  if (!ok) {
    set_error(error, path + ": " + sink.message);
    return false;
  }
  *out = std::move(result);
  return true;
}

// The simplified API suffices for writing: we always hand it plain 8-bit RGB(A).
bool write(const std::string& path, const Image& in, Channels channels, std::string* error) {
  if (in.rgba.size() != size_t{in.width} * in.height * 4) {
    set_error(error, path + ": image buffer does not match its size");
    return false;
  }
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = in.width;
  image.height = in.height;
  image.format = PNG_FORMAT_RGBA;
  const uint8_t* data = in.rgba.data();
  std::vector<uint8_t> rgb;
  if (channels == Channels::kRgb) {
    image.format = PNG_FORMAT_RGB;
    rgb.resize(size_t{in.width} * in.height * 3);
    for (size_t i = 0, n = size_t{in.width} * in.height; i < n; ++i) {
      std::memcpy(&rgb[i * 3], &in.rgba[i * 4], 3);
    }
    data = rgb.data();
  }
  if (!png_image_write_to_file(&image, path.c_str(), 0, data, 0, nullptr)) {
    set_error(error, path + ": " + image.message);
    return false;
  }
  return true;
}

}  // namespace tessera::png
