#pragma once

// What the application side answers without a server, shared by pack and tilesort: object
// names (the client owns them, so every server of a wall uses the same ones), shader sources
// joined into one wire command, debug callbacks kept here.

#include "pack_functions.h"

namespace tessera::pack {

struct ClientNames {
  PackTarget* target = nullptr;
  GLuint next_list = 1, next_texture = 1, next_buffer = 1;
};

void install_client_side(DispatchTable& t, PackTarget* target, ClientNames* names);

}  // namespace tessera::pack
