#pragma once

// Retained objects (textures, buffer objects, display lists) are not broadcast when the
// program defines them: their encoded definitions are kept here, and a server receives them
// the first time it draws with them, and again only what changed since (a sequence number
// per change, and per server the last one it has).

#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "bounds.h"
#include "known_state.h"

namespace tessera::tilesort {

// One recorded change of an object: encoded commands, meant to run with the object bound.
struct Change {
  std::uint64_t seq = 0;
  std::int64_t key = 0;  // what it defines: a later full change of the same key replaces it
  std::vector<std::byte> bytes;
};

// A texture or a buffer object: the changes that define its current contents.
struct Retained {
  unsigned int target = 0;  // what it is bound to (GL_TEXTURE_2D, GL_ARRAY_BUFFER, ...)
  std::uint64_t seq = 0;    // of its latest change
  std::vector<Change> changes;
  // Adds a change; a full one drops earlier changes of the same key (a new image of a level
  // makes the older image and its sub-images dead), so the history stays as large as the
  // object. kAllKeys (glTexStorage, glBufferData) replaces everything.
  Change& add(std::uint64_t seq, std::int64_t key, bool full);
  static constexpr std::int64_t kAllKeys = INT64_MIN;
};

// What a display list does, as far as tilesort must know: where its geometry is (boxes
// between matrix operations, so the bounds follow the matrices of the call), which lists it
// calls, which textures it binds, and the changes of the state answered locally (in order
// with the matrix operations: glPopAttrib may restore the matrix mode).
struct ListItem {
  enum Kind {
    kBox,
    kUnknown,
    kLoad,
    kMult,
    kPush,
    kPop,
    kMode,
    kCall,
    kCallMany,  // glCallLists: value indexes ListRecord::many_calls, or kUnknownCalls
    kState,
    kViewport,
    kScissor
  } kind;
  Box box;
  Mat4 matrix{};
  static constexpr unsigned int kUnknownCalls = ~0u;  // names that cannot be decoded here
  unsigned int value = 0;      // kMode: the GL matrix mode; kCall: the list; kState: index in ops
  int rect[4] = {0, 0, 0, 0};  // kViewport, kScissor: in the program's window coordinates
};

struct ListRecord {
  std::uint64_t version = 0;
  std::vector<std::byte> body;      // the encoded commands between NewList and EndList
  std::vector<std::byte> stripped;  // the same without geometry, for servers it misses
  std::vector<ListItem> items;
  std::vector<StateOp> ops;
  std::set<unsigned int> textures;
  std::set<unsigned int> lists;
  // Its glCallLists, as list names before glListBase's base (which is the one in force
  // when the list runs) is added.
  std::vector<std::vector<unsigned int>> many_calls;
  // It sets the viewport or scissor box: its glViewport/glScissor are in the program's
  // window coordinates and are rewritten for each server as the list is sent.
  bool window_rects = false;
};

}  // namespace tessera::tilesort
