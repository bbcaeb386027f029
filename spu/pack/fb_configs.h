#pragma once

// The framebuffer configurations the pack SPU offers: every combination of single/double
// buffering, alpha 0/8, depth 0/24 and stencil 0/8 over RGB8, as a GLX server would list
// them. Programs that score configs against what they asked for (glmark2 penalises a stencil
// buffer it did not request) then find an exact match; the server's window gets the buffers
// of the chosen config.

#include <array>

#include "tessera/dispatch_table.h"

namespace tessera::pack {

struct FbConfig {
  int id = 0;
  bool double_buffer = false;
  int alpha = 0, depth = 0, stencil = 0;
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
  const FbConfig& richest() const { return configs_.back(); }

 private:
  std::array<FbConfig, 16> configs_{};
};

}  // namespace tessera::pack
