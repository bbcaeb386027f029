#pragma once

// Strings that travel as one block of `count` NUL-terminated strings, one after the other
// (crShaderSource, crGetUniformIndices, crTransformFeedbackVaryings).

#include <string>
#include <vector>

#include "tessera/unpacker/unpacker.h"

namespace tessera::unpacker {

// Points `out` at each string of the block; a block that is not exactly `count` terminated
// strings is a malformed stream. A negative count is GL's own error (GL_INVALID_VALUE, raised
// before GL reads a name): no strings, and the caller makes the GL call all the same.
inline bool split_strings(Reader& r, const GLchar* joined, GLsizei bytes, GLsizei count,
                          std::vector<const GLchar*>* out) {
  out->clear();
  if (count < 0) return true;
  if (count > 65536) return r.fail("string count " + std::to_string(count));
  out->reserve(static_cast<std::size_t>(count));
  GLsizei at = 0;
  for (GLsizei i = 0; i < count; ++i) {
    out->push_back(joined + at);
    while (at < bytes && joined[at]) ++at;
    if (at >= bytes) return r.fail("string " + std::to_string(i) + " is not terminated");
    ++at;
  }
  if (at != bytes) return r.fail("bytes left after the last string");
  return true;
}

}  // namespace tessera::unpacker
