#pragma once

// Mesa 22.3 keeps the vertices of a glBegin/glEnd primitive queued after glEnd, and a later
// write into a buffer object (glBufferSubData into a uniform buffer, say) does not draw them
// first: they are drawn with the buffer's new contents. Measured with a direct program: two
// quads placed by a uniform block updated between them both land where the second belongs.
// Programs meet it through the wall, where tilesort sends client-array draws as
// glBegin/glEnd. So after glEnd (or a display list, which may hold one) the first command
// that writes a buffer object's contents is preceded by a glFlush, which draws what is
// queued. Per thread, as GL's current context is.

#include "tessera/dispatch_table.h"

namespace tessera::render {

class ImmediateFlush {
 public:
  // Wraps the slots of `table` (their current contents are the ones called).
  void install(DispatchTable& table);

 private:
  template <auto Member, class S>
  struct BufferWrite;
  template <auto Member, class S>
  struct MayDrawImmediate;
  DispatchTable next_{};
};

}  // namespace tessera::render
