#pragma once

// GLX answered without a GLX server, for terminal SPUs that stand in for one (null, pack): a
// GLX 1.4 with Tessera's extension list, and the display's own TrueColor visual.

#include "tessera/dispatch_table.h"

namespace tessera::glx {

inline constexpr const char* kExtensions =
    "GLX_ARB_create_context GLX_ARB_create_context_profile GLX_ARB_get_proc_address "
    "GLX_EXT_swap_control GLX_MESA_swap_control GLX_SGI_swap_control";

// glXQueryVersion, glXQueryExtension, glXQueryExtensionsString, glXGetClientString,
// glXQueryServerString, glXIsDirect and the swap-interval calls.
void install_identity(DispatchTable& table);

// GLX's error `glx_error` (GLXBadDrawable 2, GLXBadContext 0, ...) for request `minor`
// (X_GLXGetDrawableAttributes 29, ...) on `resource`, delivered to the program's X error
// handler as the X server would deliver it: the error code counts from the display's GLX
// error base, which glXQueryExtension says too. A negative `glx_error` is a core X error
// (-BadAlloc, -BadMatch), delivered with that code.
void raise_error(Display* d, unsigned char minor, int glx_error, XID resource);

// The screen's default-depth TrueColor visual, malloc'd (the program frees it with XFree), or
// nullptr without a display.
XVisualInfo* default_visual(Display* d, int screen);

}  // namespace tessera::glx
