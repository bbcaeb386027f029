#pragma once

// The translations of framebuffer 0 of the egl backend (egl_backend.cpp, at the top, says
// what they are): the slots that name the default framebuffer go to the FBO standing in for
// it in the context current on the calling thread. They run on the program's thread
// without the SPU's lock; each looks at the context current on its own thread.

#include "egl_views.h"

namespace tessera::render::egl {

class Framebuffer0 {
 public:
  // `current(owner)`: the views of the context current on the calling thread, or nullptr
  // when it is none of the backend's.
  using CurrentViews = ContextViews* (*)(void* owner);
  Framebuffer0(const OwnGL& gl, CurrentViews current, void* owner)
      : gl_(gl), current_(current), owner_(owner) {}
  // Replaces the slots it translates; their current contents are what it calls.
  void install(DispatchTable& t);

 private:
  struct Translations;  // egl_framebuffer0.cpp

  const OwnGL& gl_;
  CurrentViews current_;
  void* owner_;
  DispatchTable next_{};  // the slots before install() replaced any
};

}  // namespace tessera::render::egl
