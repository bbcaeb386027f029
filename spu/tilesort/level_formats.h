#pragma once

// Texture definitions are kept back until a server draws with them (retained.h), so a GL
// error one of them raises reaches the servers only at that draw, long after the program's
// glGetError asked for it. The error programs test for and run into (a depth image into a
// colour level, colour data into a depth level: GL_INVALID_OPERATION) depends only on the
// level's internal format and the call's format, so it is decided here from the
// definitions tilesort has seen, and the refused call is not kept at all, as GL keeps
// nothing of it either.
//
// What is not known for sure is not judged: a level defined while lists were compiled or
// by lists that ran, or by commands not followed here (direct state access, texture views,
// glGenerateMipmap's levels), is unknown, and its calls go on to the servers as before.

#include <cstdint>
#include <map>
#include <tuple>

namespace tessera::tilesort {

class LevelFormats {
 public:
  using Enum = std::uint32_t;

  // Level `level` of the image target (a cube face, or the texture's target) of texture
  // `name` now has `internal_format`.
  void define(std::uint32_t name, Enum image_target, int level, Enum internal_format);
  // glTexStorage*: levels [0, levels) of every image target of `target` (six faces for a
  // cube map), and no others.
  void storage(std::uint32_t name, Enum target, int levels, Enum internal_format);
  // Whatever is known of `name` (deleted, or changed by a command not followed here).
  void forget(std::uint32_t name);
  void forget_all() { levels_.clear(); }

  // The error GL raises for an image of `format` defining a level of `internal_format`
  // (glTexImage*), or 0 where they agree or where it cannot be told here.
  static Enum image_error(Enum internal_format, Enum format);
  // The same for a sub-image of `format` into that level of `name`; 0 when the level is
  // not known here.
  Enum sub_image_error(std::uint32_t name, Enum image_target, int level, Enum format) const;
  // That level's internal format, or 0.
  Enum internal_format(std::uint32_t name, Enum image_target, int level) const;

 private:
  std::map<std::tuple<std::uint32_t, Enum, int>, Enum> levels_;
};

}  // namespace tessera::tilesort
