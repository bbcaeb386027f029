#pragma once

// The application side of the queries and settings whose sizes only GL's state can tell
// (overlay.toml, "Program queries"): the client first learns the size (a uniform block's
// active uniforms, an evaluator map's order), then asks for exactly that many values; names
// travel as one block of NUL-terminated strings.

#include "tessera/dispatch/command_info.h"

namespace tessera::pack {

// `out` is the table the round trips go through (the SPU's own).
void install_client_queries(DispatchTable& t, const DispatchTable* out);

}  // namespace tessera::pack
