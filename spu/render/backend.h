#pragma once

// What the render SPU needs from a GL implementation. The SPU keeps the client's ids, which
// context is current on which thread, swap counts and frames; a backend only makes and binds
// its own objects. Every call comes with the SPU's lock held, so a backend needs no locking
// of its own.

#include <memory>
#include <string>

#include "png_io.h"
#include "tessera/dispatch_table.h"

namespace tessera::render {

struct ContextRequest {
  unsigned visual = 0;  // VisualBit
  int major = 1, minor = 0, profile = 0;
  // The program asked for a core profile (GLX_CONTEXT_CORE_PROFILE_BIT_ARB) of GL 3.1 (the
  // client sets it for a forward-compatible 3.1) or later: it gets one, with core GLSL and
  // core errors, at the version core_version() says. Anything else gets the compatibility
  // profile, which Mesa gives at the highest version it has.
  bool core() const { return (profile & 1) && (major > 3 || (major == 3 && minor >= 1)); }
  // GLX_CONTEXT_ES2_PROFILE_BIT_EXT: an OpenGL ES context of major.minor (2.0 to 3.2), which
  // only the egl backend makes.
  bool es() const { return profile & 4; }
  // GLX_CONTEXT_FLAGS_ARB (debug 1, forward-compatible 2, robust access 4), carried in the
  // profile's high 16 bits; forward-compatible only from GL 3.0, as GLX allows it.
  int flags() const {
    int f = (profile >> 16) & 0x7;
    return major >= 3 ? f : f & ~2;
  }
  // Core profiles begin at 3.2; Mesa gives its highest for any version not above it.
  int core_major() const { return major > 3 ? major : 3; }
  int core_minor() const { return major > 3 || minor > 2 ? minor : 2; }
};

class BackendContext {
 public:
  virtual ~BackendContext() = default;
};

class BackendWindow {
 public:
  virtual ~BackendWindow() = default;
  int width = 0, height = 0;
  unsigned visual = 0;
};

class Backend {
 public:
  virtual ~Backend() = default;
  // Says in messages which implementation this is, e.g. "the osmesa backend".
  virtual const std::string& description() const = 0;
  // The implementation's function for GL command `name`, or nullptr when it has none (the SPU
  // then refuses that command by name).
  virtual void* gl_proc(const char* name) = 0;
  // Called once the forwarding slots are filled, for slots the backend must see itself.
  virtual void install(DispatchTable& table) { (void)table; }

  virtual std::unique_ptr<BackendContext> create_context(const ContextRequest& request,
                                                         BackendContext* share,
                                                         std::string* error) = 0;
  virtual std::unique_ptr<BackendWindow> create_window(unsigned visual, int width, int height,
                                                       std::string* error) = 0;
  // Gives `window` a new size. Its contents are undefined afterwards, as a resized GLX
  // drawable's are. A context bound to it picks the new size up at its next make_current.
  virtual bool resize_window(BackendWindow& window, int width, int height, std::string* error) = 0;
  // Binds `ctx` to draw into `draw` and read from `read` on the calling thread. `first` is
  // true the first time `ctx` is made current at all.
  virtual bool make_current(BackendContext& ctx, BackendWindow& draw, BackendWindow& read,
                            bool first, std::string* error) = 0;
  // Unbinds `current` from the calling thread (if it still is current there: another
  // instance's backend may have bound its own context since).
  virtual void release(BackendContext& current) = 0;
  // crSwapBuffers: completes the drawing of `current` (the context current on this thread,
  // or nullptr when `window` is not current here), shows it (a double-buffered window's back
  // buffer becomes its front, and its back buffer keeps the frame, one of the contents GL
  // allows there after a swap) and copies what `window` now shows: 8-bit RGBA, top row first.
  virtual bool swap(BackendContext* current, BackendWindow& window, png::Image* out,
                    std::string* error) = 0;
  // What the window is called where people can see it (the glx backend's X window title).
  virtual void set_title(BackendWindow& window, const std::string& title) {
    (void)window;
    (void)title;
  }
};

// Whether Mesa's dispatch knows a GL command name (both backends are Mesa's).
class MesaNames {
 public:
  MesaNames();
  bool knows(const char* name) const;

 private:
  int (*offset_)(const char*) = nullptr;
};

std::unique_ptr<Backend> make_osmesa_backend(std::string* error);
std::unique_ptr<Backend> make_egl_backend(std::string* error);
// osmesa for compatibility contexts, egl for core-profile ones (auto_backend.cpp).
std::unique_ptr<Backend> make_auto_backend(std::string* error);
// `display`: an X display name; empty means $DISPLAY.
std::unique_ptr<Backend> make_glx_backend(const std::string& display, std::string* error);

}  // namespace tessera::render
