#pragma once

// X requests made for Tessera's own reasons on the program's Display (does this window still
// exist, how big is that pixmap, can GLX make this context) whose X errors are not the
// program's to see: the program gets GLX's or EGL's own error instead.

#include <X11/Xlib.h>

namespace tessera {

// Calls `f` with the program's X error handler replaced by one that drops every error, and
// puts the program's back afterwards. `f`'s requests must end in a round trip (a reply or an
// XSync), so that their errors arrive while the handler is aside.
template <class F>
auto with_x_errors_aside(F&& f) {
  struct Restore {
    XErrorHandler program;
    ~Restore() { XSetErrorHandler(program); }
  } restore{XSetErrorHandler([](Display*, XErrorEvent*) { return 0; })};
  return f();
}

}  // namespace tessera
