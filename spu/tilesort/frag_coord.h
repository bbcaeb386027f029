#pragma once

// A fragment shader that reads gl_FragCoord sees the server window's coordinates, which start
// at the tile's corner and are in mural pixels. Tilesort rewrites such a shader so that it sees
// the program's window coordinates again: every gl_FragCoord becomes
//   vec4((gl_FragCoord.xy + tessera_FragCoordOffset.xy) * tessera_FragCoordOffset.zw,
//        gl_FragCoord.zw)
// and tilesort sets the uniform on each server: the tile's origin and the mural-to-window
// scale, or (0, 0, 1, 1) while a framebuffer object is bound (nothing is tiled there).

#include <string>

namespace tessera::tilesort {

inline constexpr const char* kFragCoordUniform = "tessera_FragCoordOffset";

// The rewritten source, or false (and *out untouched) when `source` does not use gl_FragCoord
// or redeclares it (a layout qualifier for its origin or pixel centre: left alone).
// `es_context`: the shader is compiled in an OpenGL ES context, so it is GLSL ES even without
// a "#version ... es" line (GLSL ES 1.00 has none, or "#version 100").
bool rewrite_frag_coord(const std::string& source, std::string* out, bool es_context = false);

}  // namespace tessera::tilesort
