#pragma once

// GL 1.0, 2.6.3: between glBegin and glEnd only the commands that give a vertex its
// attributes, glMaterial, the evaluator points and glCallList(s) are allowed; any other
// raises GL_INVALID_OPERATION and does nothing. Through one server, a command that travels
// is judged there. But the commands answered or kept on the application side (array
// pointers, pixel store, names, strings) never reach it, and on a wall the primitive's
// commands go only where its vertices land, while the SPU's own handling of a command (a
// glBitmap's routing, a glClear sent to every tile) would break the primitive up. So every
// refused command is refused here, before any of that: the program's glGetError sees GL's
// error, and no server or client state changes.
//
// While a display list is compiled, commands inside its glBegin are compiled, not run
// (GL_COMPILE), or run and compiled (GL_COMPILE_AND_EXECUTE): they go on, and the servers
// raise the error when the list runs. The client-side commands are never compiled; they
// are refused inside an executing glBegin either way.

#include <array>

#include "tessera/dispatch/command_info.h"
#include "tessera/dispatch/tables.h"

namespace tessera::pack {

class BeginEndGuard {
 public:
  // Wraps the slots of `table` (their contents are kept and called when allowed). The guard
  // must be the table's last layer: what the SPU calls through its own table from inside a
  // primitive (an expansion of glArrayElement) must use a copy made before this.
  void install(DispatchTable& table, Refuser* errors);

  struct Entry {
    BeginEndGuard* guard;
    bool client_side;  // never compiled into a list: refused inside any executing glBegin
    RawSlot inner;
  };
  // Whether a command of `e` is refused now (and the error raised).
  bool refuse(const Entry& e);
  bool inside_ = false;   // executing between glBegin and glEnd
  GLenum compiling_ = 0;  // the mode of the display list being compiled, or 0
  DispatchTable next_{};

 private:
  Refuser* errors_ = nullptr;
  std::array<Entry, kCommandCount> entries_{};
};

}  // namespace tessera::pack
