#pragma once

// The framebuffer configurations the pack SPU offers: every combination of single/double
// buffering, alpha 0/8, depth 0/24, stencil 0/8 and no or 4 samples over RGB8, as a GLX
// server would list them (4 is the one sample count llvmpipe has). Programs that score configs
// against what they asked for (glmark2 penalises a stencil buffer it did not request) then find an
// exact match; the server's window gets the buffers of the chosen config.

#include <array>

#include "tessera/dispatch_table.h"

namespace tessera::pack {

inline constexpr int kMultisampleSamples = 4;
// A pbuffer's largest side: the render SPU's largest window (spu/render/render_spu.h,
// kMaxWindowSize).
inline constexpr int kMaxPbufferSide = 16384;

struct FbConfig {
  int id = 0;
  bool double_buffer = false;
  int alpha = 0, depth = 0, stencil = 0, samples = 0;
  // crCreateContext / crWindowCreate visual bits.
  GLuint visual_bits() const;
  // glXGetFBConfigAttrib / glXGetConfig; `visual_id` is the display's TrueColor visual.
  int attrib(int name, int visual_id) const;
};

class FbConfigs {
 public:
  FbConfigs();
  // glXChooseFBConfig: the configs meeting `attribs` (GLX 1.4 rules: sizes are minimums,
  // booleans and types exact, GLX_DONT_CARE ignored), smallest first; malloc'd for XFree.
  GLXFBConfig* choose(const int* attribs, int* n) const;
  GLXFBConfig* all(int* n) const { return choose(nullptr, n); }
  // The config behind a handle we gave out, or nullptr.
  const FbConfig* find(GLXFBConfig c) const;
  // The config glXChooseVisual's attribute list asks for (old-style, True/False flags).
  const FbConfig& for_visual_attribs(const int* attribs) const;
  // Every buffer, single-sampled: what glXChooseVisual programs get (multisampling changes
  // what they read back, and they would have to ask for it).
  const FbConfig& richest() const { return configs_[15]; }

 private:
  std::array<FbConfig, 32> configs_{};
};

}  // namespace tessera::pack
