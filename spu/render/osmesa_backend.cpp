// The osmesa backend: Mesa's off-screen interface (llvmpipe), with no display at all.
//
// What Mesa 22.3's OSMesa does and this file works around:
// - A context draws into storage of its own and copies it into the bound user buffer at
//   glFlush/glFinish. So a window's buffer holds what was last flushed into it, and the
//   pixels drawn follow the context, not the window: a second context bound to the same
//   window starts from its own storage. (The egl backend shares window storage properly.)
// - The framebuffer is single-buffered, but Mesa accepts GL_BACK and friends for it and
//   maps them to the one buffer. That one buffer is the back buffer; the SPU's copy taken at
//   swap time is the front.
// - The copy into the user buffer happens only while the default framebuffer is bound for
//   drawing, so a swap with an FBO bound unbinds it around the glFinish.

#include <GL/osmesa.h>
// After osmesa.h (which includes gl.h): glext.h needs gl.h's types.
#include <GL/glext.h>

#include <cstring>
#include <vector>

#include "backend.h"
#include "render_spu.h"
#include "tessera/log.h"

namespace tessera::render {
namespace {

// One window-sized RGBA8 buffer, bottom row first (OSMESA_Y_UP). Shared, because a context
// keeps copying into the buffer it was bound to until it is bound to another one, even when
// the window has been resized or destroyed meanwhile.
struct Pixels {
  int width = 0, height = 0;
  std::vector<unsigned char> rgba;
};

std::shared_ptr<Pixels> new_pixels(int width, int height, std::string* error) {
  try {
    auto p = std::make_shared<Pixels>();
    p->width = width;
    p->height = height;
    p->rgba.assign(std::size_t(width) * std::size_t(height) * 4, 0);
    return p;
  } catch (const std::bad_alloc&) {
    *error = "no memory for a " + std::to_string(width) + "x" + std::to_string(height) + " window";
    return nullptr;
  }
}

class OsmesaWindow : public BackendWindow {
 public:
  std::shared_ptr<Pixels> pixels;
};

class OsmesaContext : public BackendContext {
 public:
  explicit OsmesaContext(OSMesaContext c) : ctx(c) {}
  ~OsmesaContext() override { OSMesaDestroyContext(ctx); }
  OSMesaContext ctx;
  std::shared_ptr<Pixels> bound;
  bool warned_read = false;
};

// The GL functions the backend calls itself.
struct OwnGL {
  void (*GetIntegerv)(GLenum, GLint*) = nullptr;
  void (*BindFramebuffer)(GLenum, GLuint) = nullptr;
  void (*Finish)() = nullptr;
  void (*DrawBuffer)(GLenum) = nullptr;
  void (*ReadBuffer)(GLenum) = nullptr;
};

template <class F>
void lookup(F*& fn, void* proc) {
  fn = reinterpret_cast<F*>(proc);
}

class OsmesaBackend : public Backend {
 public:
  OsmesaBackend() {
    lookup(gl_.GetIntegerv, gl_proc("glGetIntegerv"));
    lookup(gl_.BindFramebuffer, gl_proc("glBindFramebuffer"));
    lookup(gl_.Finish, gl_proc("glFinish"));
    lookup(gl_.DrawBuffer, gl_proc("glDrawBuffer"));
    lookup(gl_.ReadBuffer, gl_proc("glReadBuffer"));
  }

  bool ok(std::string* error) const {
    if (gl_.GetIntegerv && gl_.Finish && gl_.DrawBuffer && gl_.ReadBuffer) return true;
    *error = "OSMesa does not provide glGetIntegerv, glFinish, glDrawBuffer or glReadBuffer";
    return false;
  }

  const std::string& description() const override { return description_; }

  void* gl_proc(const char* name) override {
    if (!names_.knows(name)) return nullptr;
    return reinterpret_cast<void*>(OSMesaGetProcAddress(name));
  }

  std::unique_ptr<BackendContext> create_context(const ContextRequest& req, BackendContext* share,
                                                 std::string* error) override {
    OSMesaContext shared = share ? static_cast<OsmesaContext*>(share)->ctx : nullptr;
    // Always the compatibility profile: it runs core-profile programs too, and Mesa gives
    // the highest version it has (4.5) for any version asked that is not above it.
    auto attribs = [&](int major, int minor) {
      return std::vector<int>{OSMESA_FORMAT,
                              OSMESA_RGBA,
                              OSMESA_DEPTH_BITS,
                              req.visual & kVisualDepth ? 24 : 0,
                              OSMESA_STENCIL_BITS,
                              req.visual & kVisualStencil ? 8 : 0,
                              OSMESA_ACCUM_BITS,
                              req.visual & kVisualAccum ? 16 : 0,
                              OSMESA_PROFILE,
                              OSMESA_COMPAT_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION,
                              major,
                              OSMESA_CONTEXT_MINOR_VERSION,
                              minor,
                              0};
    };
    int major = req.major >= 1 ? req.major : 1,
        minor = req.major >= 1 && req.minor >= 0 ? req.minor : 0;
    OSMesaContext c = OSMesaCreateContextAttribs(attribs(major, minor).data(), shared);
    if (!c && (major != 1 || minor != 0)) {
      log_warn("render: OSMesa has no GL " + std::to_string(major) + "." + std::to_string(minor) +
               " compatibility context; using the highest version it has");
      c = OSMesaCreateContextAttribs(attribs(1, 0).data(), shared);
    }
    if (!c) {
      *error = "OSMesaCreateContextAttribs failed";
      return nullptr;
    }
    return std::make_unique<OsmesaContext>(c);
  }

  std::unique_ptr<BackendWindow> create_window(unsigned visual, int width, int height,
                                               std::string* error) override {
    auto w = std::make_unique<OsmesaWindow>();
    w->pixels = new_pixels(width, height, error);
    if (!w->pixels) return nullptr;
    w->width = width;
    w->height = height;
    w->visual = visual;
    return w;
  }

  bool resize_window(BackendWindow& window, int width, int height, std::string* error) override {
    auto& w = static_cast<OsmesaWindow&>(window);
    std::shared_ptr<Pixels> p = new_pixels(width, height, error);
    if (!p) return false;
    w.pixels = std::move(p);
    w.width = width;
    w.height = height;
    return true;
  }

  bool make_current(BackendContext& context, BackendWindow& draw, BackendWindow& read, bool first,
                    std::string* error) override {
    auto& c = static_cast<OsmesaContext&>(context);
    auto& w = static_cast<OsmesaWindow&>(draw);
    if (&read != &draw && !c.warned_read) {
      c.warned_read = true;
      log_warn(
          "render: the osmesa backend cannot read from another window than it draws to; "
          "reading from the draw window");
    }
    Pixels& p = *w.pixels;
    if (!OSMesaMakeCurrent(c.ctx, p.rgba.data(), GL_UNSIGNED_BYTE, p.width, p.height)) {
      *error = "OSMesaMakeCurrent failed for a " + std::to_string(p.width) + "x" +
               std::to_string(p.height) + " buffer";
      return false;
    }
    OSMesaPixelStore(OSMESA_Y_UP, 1);
    c.bound = w.pixels;
    if (first && (w.visual & kVisualDouble)) {
      // A double-buffered GLX drawable starts with GL_BACK selected; Mesa maps it onto the
      // single OSMesa buffer, and programs that ask see what they expect.
      gl_.DrawBuffer(GL_BACK);
      gl_.ReadBuffer(GL_BACK);
    }
    return true;
  }

  void release(BackendContext& current) override {
    if (OSMesaGetCurrentContext() == static_cast<OsmesaContext&>(current).ctx)
      OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  }

  bool read_frame(BackendContext* current, BackendWindow& window, png::Image* out,
                  std::string* error) override {
    auto& w = static_cast<OsmesaWindow&>(window);
    if (current) {
      auto* c = static_cast<OsmesaContext*>(current);
      if (OSMesaGetCurrentContext() != c->ctx) {
        *error = "its context is no longer current on this thread (another render SPU bound one)";
        return false;
      }
      GLint fbo = 0;
      if (gl_.BindFramebuffer) gl_.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &fbo);
      if (fbo) gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      gl_.Finish();
      if (fbo) gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(fbo));
    }
    const Pixels& p = *w.pixels;
    try {
      *out = png::Image(static_cast<uint32_t>(p.width), static_cast<uint32_t>(p.height));
    } catch (const std::bad_alloc&) {
      *error = "no memory for a copy of the frame";
      return false;
    }
    const std::size_t stride = std::size_t(p.width) * 4;
    for (int y = 0; y < p.height; ++y)
      std::memcpy(out->pixel(0, static_cast<uint32_t>(p.height - 1 - y)), &p.rgba[y * stride],
                  stride);
    return true;
  }

 private:
  std::string description_ = "the osmesa backend (Mesa OSMesa)";
  MesaNames names_;
  OwnGL gl_;
};

}  // namespace

std::unique_ptr<Backend> make_osmesa_backend(std::string* error) {
  auto b = std::make_unique<OsmesaBackend>();
  if (!b->ok(error)) return nullptr;
  return b;
}

}  // namespace tessera::render
