#pragma once

// render: the terminal SPU of a server-side chain. GL commands go to the current context of a
// GL implementation (the backend: OSMesa or EGL from Mesa); Tessera's cr* window-system
// commands create, bind, resize and swap that implementation's contexts and windows. Ids
// are the client's numbers; every instance keeps its own id maps.
//
// In-process users (tests, a server that shows frames itself) reach the methods below with
// static_cast<RenderSpu&>(chain.spu(i)) when chain.names()[i] == "render". They are virtual
// because the SPU lives in a dlopen'ed module whose symbols the caller cannot link to.

#include <cstdint>

#include "png_io.h"
#include "tessera/spu/spu.h"

namespace tessera::render {

// crCreateContext / crWindowCreate visual bits.
enum VisualBit : unsigned {
  kVisualDouble = 1,
  kVisualDepth = 2,
  kVisualStencil = 4,
  kVisualAlpha = 8,
  kVisualAccum = 16,
  kVisualMultisample = 32,  // with the sample count in bits 8-15 (0 there means 4)
};
inline int visual_samples(unsigned visual) {
  if (!(visual & kVisualMultisample)) return 0;
  int n = static_cast<int>((visual >> 8) & 0xFFu);
  return n ? n : 4;
}

// Windows larger than this in either direction are refused (llvmpipe's limit too).
inline constexpr int kMaxWindowSize = 16384;

class RenderSpu : public Spu {
 public:
  // "osmesa", "egl" or "glx".
  virtual const char* backend_name() const = 0;
  // The picture window `window` showed at its last crSwapBuffers: 8-bit RGBA, rows top to
  // bottom, as written to the PNG (which drops alpha). False when the window does not exist
  // or has not swapped yet.
  virtual bool last_frame(GLuint window, png::Image* out) const = 0;
  // How many times `window` has swapped (the number the next frame file will carry); 0 for an
  // unknown window.
  virtual std::uint64_t swap_count(GLuint window) const = 0;
};

}  // namespace tessera::render
