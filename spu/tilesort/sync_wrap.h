#pragma once

// Wraps every sync command (it returns a value or writes output) so that its request is
// routed before it is encoded: queries go to one server, commands that also create or change
// something (glGen*, glCreate*, glMapBuffer, glRenderMode, ...) to all of them, whose answers
// must then agree. One thunk per signature serves every slot, as in dispatch/src/tables.cpp.

#include <array>

#include "tessera/dispatch/command_info.h"

namespace tessera::tilesort {

class SyncRouting {
 public:
  virtual ~SyncRouting() = default;
  // Called around the wrapped command; `slot` says which.
  virtual void before_sync(std::size_t slot) = 0;
  virtual void after_sync(std::size_t slot) = 0;
};

class SyncWrapper {
 public:
  // Wraps the sync, non-window-system slots of `table` (their current contents are kept and
  // called inside the wrapper).
  void wrap(DispatchTable& table, SyncRouting* routing);

  struct Entry {
    SyncRouting* routing;
    std::size_t slot;
    RawSlot inner;
  };

 private:
  std::array<Entry, kCommandCount> entries_{};
};

}  // namespace tessera::tilesort
