#include "level_formats.h"

namespace tessera::tilesort {
namespace {

using Enum = LevelFormats::Enum;

constexpr Enum kDepthComponent = 0x1902, kDepthStencil = 0x84F9, kStencilIndex = 0x1901,
               kColorIndex = 0x1900, kInvalidOperation = 0x0502;
constexpr Enum kCubeMap = 0x8513, kCubeFaceFirst = 0x8515, kCubeFaceLast = 0x851A;

enum class Kind { kUnknown, kColor, kDepth };

bool in(Enum e, Enum first, Enum last) {
  return e >= first && e <= last;
}

// What GL makes of an internal format, where the answer is certain: the colour formats a
// program may name (unsized, sized, integer, sRGB, float, snorm) and the depth and
// depth-stencil ones. Stencil-only, YCbCr and compressed formats have rules of their own,
// and a name that is no format raises another error first: those are unknown.
Kind internal_kind(Enum f) {
  switch (f) {
    case kDepthComponent:
    case kDepthStencil:
    case 0x81A5:  // GL_DEPTH_COMPONENT16
    case 0x81A6:  // GL_DEPTH_COMPONENT24
    case 0x81A7:  // GL_DEPTH_COMPONENT32
    case 0x8CAC:  // GL_DEPTH_COMPONENT32F
    case 0x88F0:  // GL_DEPTH24_STENCIL8
    case 0x8CAD:  // GL_DEPTH32F_STENCIL8
      return Kind::kDepth;
    case 1:
    case 2:
    case 3:
    case 4:
    case 0x1903:  // GL_RED
    case 0x1906:  // GL_ALPHA
    case 0x1907:  // GL_RGB
    case 0x1908:  // GL_RGBA
    case 0x1909:  // GL_LUMINANCE
    case 0x190A:  // GL_LUMINANCE_ALPHA
    case 0x2A10:  // GL_R3_G3_B2
    case 0x8049:  // GL_INTENSITY
    case 0x8227:  // GL_RG
    case 0x8C3A:  // GL_R11F_G11F_B10F
    case 0x8C3D:  // GL_RGB9_E5
    case 0x8D62:  // GL_RGB565
    case 0x906F:  // GL_RGB10_A2UI
      return Kind::kColor;
    default:
      break;
  }
  if (in(f, 0x803B, 0x805B) ||  // GL_ALPHA4 .. GL_RGBA16
      in(f, 0x8229, 0x823C) ||  // GL_R8 .. GL_RG32UI
      in(f, 0x8814, 0x881B) ||  // GL_RGBA32F .. GL_RGB16F (and the alpha/luminance floats)
      in(f, 0x8C40, 0x8C47) ||  // GL_SRGB .. GL_SLUMINANCE8
      in(f, 0x8D70, 0x8D8F) ||  // GL_RGBA32UI .. GL_RGB8I (and the alpha/luminance integers)
      in(f, 0x8F94, 0x8F9B))    // GL_R8_SNORM .. GL_RGBA16_SNORM
    return Kind::kColor;
  return Kind::kUnknown;
}

// The same for a pixel format: kUnknown for a name that is no format (GL_INVALID_ENUM).
Kind format_kind(Enum f) {
  switch (f) {
    case kDepthComponent:
    case kDepthStencil:
      return Kind::kDepth;
    case kColorIndex:
    case kStencilIndex:
    case 0x1903:  // GL_RED
    case 0x1904:  // GL_GREEN
    case 0x1905:  // GL_BLUE
    case 0x1906:  // GL_ALPHA
    case 0x1907:  // GL_RGB
    case 0x1908:  // GL_RGBA
    case 0x1909:  // GL_LUMINANCE
    case 0x190A:  // GL_LUMINANCE_ALPHA
    case 0x80E0:  // GL_BGR
    case 0x80E1:  // GL_BGRA
    case 0x8227:  // GL_RG
    case 0x8228:  // GL_RG_INTEGER
      return Kind::kColor;
    default:
      break;
  }
  if (in(f, 0x8D94, 0x8D9B))  // GL_RED_INTEGER .. GL_BGRA_INTEGER
    return Kind::kColor;
  return Kind::kUnknown;
}

}  // namespace

void LevelFormats::define(std::uint32_t name, Enum image_target, int level, Enum internal_format) {
  levels_[{name, image_target, level}] = internal_format;
}

void LevelFormats::storage(std::uint32_t name, Enum target, int levels, Enum internal_format) {
  forget(name);
  for (int l = 0; l < levels; ++l) {
    if (target != kCubeMap) {
      define(name, target, l, internal_format);
      continue;
    }
    for (Enum face = kCubeFaceFirst; face <= kCubeFaceLast; ++face)
      define(name, face, l, internal_format);
  }
}

void LevelFormats::forget(std::uint32_t name) {
  levels_.erase(levels_.lower_bound({name, 0, INT32_MIN}),
                levels_.lower_bound({name + 1, 0, INT32_MIN}));
}

Enum LevelFormats::image_error(Enum internal_format, Enum format) {
  Kind in_kind = internal_kind(internal_format), fmt_kind = format_kind(format);
  if (in_kind == Kind::kUnknown || fmt_kind == Kind::kUnknown) return 0;
  // GL_COLOR_INDEX and GL_STENCIL_INDEX data are no colour for a colour level (the first
  // is remapped to one through the pixel maps, so it is let through), nor depth for a
  // depth level.
  if (in_kind == Kind::kColor)
    return fmt_kind == Kind::kDepth || format == kStencilIndex ? kInvalidOperation : 0;
  return fmt_kind == Kind::kDepth ? 0 : kInvalidOperation;
}

Enum LevelFormats::sub_image_error(std::uint32_t name, Enum image_target, int level,
                                   Enum format) const {
  Enum internal = internal_format(name, image_target, level);
  return internal ? image_error(internal, format) : 0;
}

Enum LevelFormats::internal_format(std::uint32_t name, Enum image_target, int level) const {
  auto it = levels_.find({name, image_target, level});
  return it == levels_.end() ? 0 : it->second;
}

}  // namespace tessera::tilesort
