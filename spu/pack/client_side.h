#pragma once

// What the application side answers without a server, shared by pack and tilesort: object
// names (the client owns them, so every server of a wall uses the same ones), shader sources
// joined into one wire command, debug callbacks kept here.

#include <atomic>
#include <map>
#include <vector>

#include "pack_functions.h"
#include "sync_objects.h"
#include "tessera/dispatch/tables.h"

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
  // The current context is a core profile, whose GL refuses names it did not make: there
  // glGenTextures and glGenBuffers ask the server (through a wall, every server, which make
  // the same names from the same calls).
  bool core = false;
  decltype(DispatchTable::glGenTextures) server_gen_textures{};
  decltype(DispatchTable::glGenBuffers) server_gen_buffers{};
  SyncObjects own_syncs;
  SyncObjects* syncs = &own_syncs;  // or the program's, shared by its threads
  SyncSlots sync_slots;
};

// GL errors the application side finds itself go to `errors` (the SPU's, which its
// glGetError reports first).
void install_client_side(DispatchTable& t, PackTarget* target, ClientNames* names, Refuser* errors);

// A mapped range of the buffer bound to `target`, as client memory.
void* map_buffer_range(ClientNames* names, GLenum target, GLintptr offset, GLsizeiptr length,
                       GLbitfield access);
GLboolean unmap_buffer(ClientNames* names, GLenum target);

}  // namespace tessera::pack
