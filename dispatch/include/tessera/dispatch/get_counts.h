#pragma once

#include "tessera/gl_types.h"

namespace tessera {

// How many values glGet* writes for `pname` (from the overlay's [get_counts]; 1 otherwise).
int get_value_count(GLenum pname);

}  // namespace tessera
