#pragma once

// What the application side answers without a server, shared by pack and tilesort: object
// names (the client owns them, so every server of a wall uses the same ones), shader sources
// joined into one wire command, debug callbacks kept here.

#include <atomic>
#include <map>
#include <vector>

#include "pack_functions.h"

namespace tessera::pack {

// The next free names; shared by the threads of a program, so atomic.
struct NameCounters {
  std::atomic<GLuint> list{1}, texture{1}, buffer{1};
};

struct ClientNames {
  PackTarget* target = nullptr;
  NameCounters own;
  NameCounters* counters = &own;  // or the program's, shared by its threads
  // A mapped buffer is memory here: read from the server when mapped for reading, written
  // back when unmapped after a mapping for writing. `out` is the table those round trips and
  // writes go through (the SPU's own).
  const DispatchTable* out = nullptr;
  struct Mapping {
    GLintptr offset = 0;
    bool write = false;
    std::vector<unsigned char> data;
  };
  std::map<GLenum, Mapping> mapped;  // by target
};

void install_client_side(DispatchTable& t, PackTarget* target, ClientNames* names);

// A mapped range of the buffer bound to `target`, as client memory.
void* map_buffer_range(ClientNames* names, GLenum target, GLintptr offset, GLsizeiptr length,
                       GLbitfield access);
GLboolean unmap_buffer(ClientNames* names, GLenum target);

}  // namespace tessera::pack
