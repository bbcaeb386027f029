#pragma once

#include "tessera/unpacker/unpacker.h"

namespace tessera::unpacker {

// Installs the hand-written decoders of the pixel-transfer commands (glTexImage*,
// glTexSubImage*, glDrawPixels, glBitmap, glPolygonStipple, glReadPixels,
// glGetPolygonStipple; docs/wire-format.md, "Pixel transfer").
void register_pixel_decoders(Unpacker& unpacker);

}  // namespace tessera::unpacker
