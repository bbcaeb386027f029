#pragma once

// GLX answered on the application side for SPUs that stand in for a GLX server (pack,
// tilesort): visuals and FBConfigs from a fixed list, contexts as ids, the program's X window
// only measured. What a context, a make-current and a swap mean on the wire is the SPU's.

#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <map>
#include <mutex>
#include <string>

#include "fb_configs.h"
#include "tessera/dispatch/command_info.h"
#include "tessera/net/handshake.h"

namespace tessera::pack {

// The GLX drawables a program made that X does not know of as such (GLX windows' configs,
// pbuffers), shared by the frontends of its threads: a pbuffer made in one thread is drawn in
// by another.
struct GlxDrawables {
  // A pbuffer is a server window only: its id is an XID of the display's (XAllocID), which
  // names nothing on the X server.
  struct Pbuffer {
    int width = 0, height = 0, config = 0;
    bool preserved = true, largest = false;
  };
  // A GLX pixmap is a server window too; the X pixmap is its front buffer, which the SPU
  // fills from the server's when GL says the rendering is done (GlxFrontend::pixmap_done).
  struct Pixmap {
    unsigned long x = 0;  // the X Pixmap
    int width = 0, height = 0, config = 0;
  };
  std::mutex mu;
  std::map<GLXDrawable, Pixmap> pixmaps;     // by GLX pixmap id
  std::map<GLXDrawable, int> window_config;  // glXCreateWindow's: GLX_FBCONFIG_ID
  std::map<GLXDrawable, Pbuffer> pbuffers;
  std::map<GLXDrawable, int> swap_interval;  // glXSwapIntervalEXT's, for glXQueryDrawable
};

class GlxFrontend {
 public:
  virtual ~GlxFrontend() = default;
  // Overrides the GLX slots of `table`.
  void install_glx(DispatchTable& table);
  // Wraps the table's glFinish and glFlush, once the SPU's own are in it: after either, a
  // GLX pixmap current for drawing gets the picture (GLX: its contents are defined after
  // glFinish and glXWaitGL; a flush is where Mesa's own pixmaps get it too).
  void wrap_pixmap_flushes(DispatchTable& table);

  // Whether a context of this version and profile (GLX_CONTEXT_PROFILE_MASK_ARB, as
  // glXCreateContextAttribsARB here settles it) is a core profile: the server makes one
  // (spu/render/backend.h, ContextRequest::core), whose GL refuses object names it did not
  // make and every fixed-function call.
  static bool core_profile(int major, int minor, int profile) {
    return (profile & 1) && (major > 3 || (major == 3 && minor >= 1));
  }

  // GLX_CONTEXT_ES2_PROFILE_BIT_EXT: an OpenGL ES context of that version, as the
  // server's egl backend makes them (spu/render/backend.h, ContextRequest::es).
  static constexpr int kES_BIT = 0x4;
  static bool es_profile(int profile) { return profile & kES_BIT; }
  // A context flag of the wire's (crCreateContext's profile, high 16 bits) besides GLX's:
  // made with GLX_CONTEXT_RELEASE_BEHAVIOR_NONE_ARB, so letting go of it does not flush and
  // GL_CONTEXT_RELEASE_BEHAVIOR answers GL_NONE.
  static constexpr int kWireReleaseNone = 0x8;
  static bool releases_without_flush(int profile) { return (profile >> 16) & kWireReleaseNone; }

  static GLuint ctx_id(GLXContext c) {
    return static_cast<GLuint>(reinterpret_cast<std::uintptr_t>(c));
  }
  // The size of a drawable: a pbuffer's own, else as X reports it (0x0 when there is none).
  void drawable_size(Display* d, GLXDrawable w, int* width, int* height);

 protected:
  // A new context id for `config` (the handle is the id itself: the faker only compares
  // handles, nothing dereferences them).
  virtual GLXContext create_context(const FbConfig& config, GLXContext share, int major, int minor,
                                    int profile) = 0;
  virtual void destroy_context(GLXContext c) = 0;
  virtual void make_current_on_wire(Display* d, GLXDrawable draw, GLXDrawable read,
                                    GLXContext c) = 0;
  virtual void swap(Display* d, GLXDrawable drawable) = 0;
  virtual void finish() = 0;
  // `old` is no longer current on this thread: what it queued goes to the servers, unless
  // it releases without a flush.
  virtual void released(GLXContext old) = 0;
  // What the servers said of themselves (GLX_MESA_query_renderer answers from it).
  virtual const net::ServerInfo& server_info() const = 0;
  // Whether the servers make OpenGL ES contexts: GLX then offers them.
  virtual bool makes_es() const = 0;
  // The drawable is gone (glXDestroyPbuffer, glXDestroyWindow): so is its server window,
  // once no context has it current there.
  virtual void drawable_destroyed(GLXDrawable drawable) = 0;
  // Fills X pixmap `pixmap.x` with what GLX pixmap `drawable`'s server window holds.
  virtual void put_pixmap(Display* d, GLXDrawable drawable, const GlxDrawables::Pixmap& pixmap) = 0;

  // Whether `d` is one of the program's pbuffers (no X window shows it).
  bool is_pbuffer(GLXDrawable d) {
    std::lock_guard lock(drawables_->mu);
    return drawables_->pbuffers.count(d) != 0;
  }
  bool is_pixmap(GLXDrawable d) {
    std::lock_guard lock(drawables_->mu);
    return drawables_->pixmaps.count(d) != 0;
  }
  // The visual bits of `drawable`'s server window for a context of `visual`: a GLX pixmap's
  // has one colour buffer, the X pixmap's picture (swaps of it are ignored).
  GLuint server_visual(GLXDrawable drawable, GLuint visual);
  // Frontends of one program's threads share their drawables.
  void share_drawables(GlxDrawables* shared) { drawables_ = shared; }

  const FbConfig& config_of(GLXFBConfig c) const {
    const FbConfig* f = configs_.find(c);
    return f ? *f : configs_.richest();
  }

  FbConfigs configs_;
  Display* cur_dpy_ = nullptr;
  GLXDrawable cur_draw_ = 0, cur_read_ = 0;
  GLXContext cur_ctx_ = nullptr;

 private:
  static GlxFrontend* self(void* s) { return static_cast<GlxFrontend*>(s); }
  void make_current(Display* d, GLXDrawable w, GLXDrawable r, GLXContext c);
  static int visual_id(Display* d);
  static bool window_exists(Display* d, Window w);
  const char* glx_extensions();
  std::once_flag extensions_once_;
  std::string extensions_;
  GLXContext create_context_attribs(Display* d, GLXFBConfig config, GLXContext share,
                                    const int* attribs);
  GLXPbuffer create_pbuffer(Display* d, GLXFBConfig config, int width, int height,
                            const int* attribs);
  void destroy_pbuffer(Display* d, GLXPbuffer p);
  // A pbuffer or GLX pixmap goes, with its server window; one not known is `glx_error` of
  // GLX request `minor`.
  void destroy_offscreen(Display* d, GLXDrawable id, bool pixmap, unsigned char minor,
                         int glx_error);
  // A GLX drawable attribute of a pbuffer; false when `p` is none.
  bool pbuffer_attrib(GLXDrawable p, int attr, unsigned int* v);
  // GLX_WIDTH, GLX_HEIGHT and GLX_FBCONFIG_ID of an off-screen drawable; false for another.
  static bool size_attrib(int attr, int width, int height, int config, unsigned int* v);
  // glx_pixmaps.cpp. `minor` is the GLX request whose X error a failure raises.
  GLXPixmap create_pixmap(Display* d, const FbConfig& config, Pixmap pixmap, unsigned char minor);
  void destroy_pixmap(Display* d, GLXPixmap p, unsigned char minor);
  bool pixmap_attrib(GLXDrawable p, int attr, unsigned int* v);
  void install_pixmaps(DispatchTable& t);
  // glx_query_renderer.cpp: GLX_MESA_query_renderer.
  void install_query_renderer(DispatchTable& t);
  bool renderer_integer(int attribute, unsigned* value);
  const char* renderer_string(int attribute);
  // GL is done drawing into `drawable` for now: a GLX pixmap gets its picture.
  void pixmap_done(GLXDrawable drawable);
  decltype(DispatchTable::glFinish) pixmap_finish_{};
  decltype(DispatchTable::glFlush) pixmap_flush_{};

  decltype(DispatchTable::glXGetClientString) identity_client_string_{};
  decltype(DispatchTable::glXQueryServerString) identity_server_string_{};
  GlxDrawables own_drawables_;
  GlxDrawables* drawables_ = &own_drawables_;
};

}  // namespace tessera::pack
