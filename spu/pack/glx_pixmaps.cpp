// GLX pixmaps. The X server's GLX would render into the X pixmap itself; here the rendering
// is the servers', into a server window of the pixmap's size, and the X pixmap (GLX: "the
// front left buffer" of the GLX pixmap) is filled from it whenever GL says the picture is
// there: glFinish, glXWaitGL, glFlush, a swap (which exchanges no buffers of a pixmap, as
// GLX says, but flushes) and the context letting go of the pixmap.

#include "glx_frontend.h"
#include "local_glx.h"
#include "tessera/spu/x_errors_aside.h"

namespace tessera::pack {
namespace {
constexpr unsigned char kX_GLXCreateGLXPixmap = 13, kX_GLXDestroyGLXPixmap = 15,
                        kX_GLXCreatePixmap = 22, kX_GLXDestroyPixmap = 23;
constexpr int kGLXBadPixmap = 3, kGLXBadFBConfig = 9;
constexpr GLuint kVisualDouble = 1;  // spu/render/render_spu.h

// The pixmap's size and depth, asked with the program's error handler set aside: a pixmap
// that does not exist is GLX's BadPixmap for the program, not the geometry request's error.
bool pixmap_geometry(Display* d, Pixmap p, unsigned* width, unsigned* height, unsigned* depth) {
  if (!d || !p) return false;
  XSync(d, False);
  ::Window root;
  int x, y;
  unsigned border;
  return with_x_errors_aside(
      [&] { return XGetGeometry(d, p, &root, &x, &y, width, height, &border, depth) != 0; });
}
}  // namespace

GLuint GlxFrontend::server_visual(GLXDrawable drawable, GLuint visual) {
  return is_pixmap(drawable) ? visual & ~kVisualDouble : visual;
}

GLXPixmap GlxFrontend::create_pixmap(Display* d, const FbConfig& config, Pixmap pixmap,
                                     unsigned char minor) {
  unsigned width = 0, height = 0, depth = 0;
  if (!pixmap_geometry(d, pixmap, &width, &height, &depth)) {
    glx::raise_error(d, minor, -BadPixmap, pixmap);
    return 0;
  }
  // Every config here has the display's TrueColor visual: the pixmap must have its depth.
  XVisualInfo* vi = glx::default_visual(d, DefaultScreen(d));
  const unsigned visual_depth = vi ? unsigned(vi->depth) : 0;
  if (vi) XFree(vi);
  if (depth != visual_depth) {
    glx::raise_error(d, minor, -BadMatch, pixmap);
    return 0;
  }
  GlxDrawables::Pixmap px;
  px.x = pixmap;
  px.width = int(width);
  px.height = int(height);
  px.config = config.id;
  GLXPixmap id = XAllocID(d);
  if (!id) return 0;
  std::lock_guard lock(drawables_->mu);
  drawables_->pixmaps[id] = px;
  return id;
}

void GlxFrontend::destroy_pixmap(Display* d, GLXPixmap p, unsigned char minor) {
  destroy_offscreen(d, p, true, minor, kGLXBadPixmap);
}

bool GlxFrontend::pixmap_attrib(GLXDrawable p, int attr, unsigned int* v) {
  std::lock_guard lock(drawables_->mu);
  auto it = drawables_->pixmaps.find(p);
  if (it == drawables_->pixmaps.end()) return false;
  const GlxDrawables::Pixmap& px = it->second;
  if (!size_attrib(attr, px.width, px.height, px.config, v)) *v = 0;
  return true;
}

void GlxFrontend::pixmap_done(GLXDrawable drawable) {
  GlxDrawables::Pixmap px;
  {
    std::lock_guard lock(drawables_->mu);
    auto it = drawables_->pixmaps.find(drawable);
    if (it == drawables_->pixmaps.end()) return;
    px = it->second;
  }
  put_pixmap(cur_dpy_, drawable, px);
}

void GlxFrontend::wrap_pixmap_flushes(DispatchTable& t) {
  pixmap_finish_ = t.glFinish;
  pixmap_flush_ = t.glFlush;
  t.glFinish = {[](void* s) {
                  auto* f = static_cast<GlxFrontend*>(s);
                  f->pixmap_finish_();
                  if (f->cur_ctx_) f->pixmap_done(f->cur_draw_);
                },
                this};
  t.glFlush = {[](void* s) {
                 auto* f = static_cast<GlxFrontend*>(s);
                 f->pixmap_flush_();
                 if (f->cur_ctx_) f->pixmap_done(f->cur_draw_);
               },
               this};
}

void GlxFrontend::install_pixmaps(DispatchTable& t) {
  // glXCreateGLXPixmap's visual is the display's (every config has it): the richest config
  // of it, as glXChooseVisual gives.
  t.glXCreateGLXPixmap = {[](void* s, Display* d, XVisualInfo*, Pixmap p) -> GLXPixmap {
                            auto* f = static_cast<GlxFrontend*>(s);
                            return f->create_pixmap(d, f->configs_.richest(), p,
                                                    kX_GLXCreateGLXPixmap);
                          },
                          this};
  t.glXCreatePixmap = {[](void* s, Display* d, GLXFBConfig c, Pixmap p, const int*) -> GLXPixmap {
                         auto* f = static_cast<GlxFrontend*>(s);
                         const FbConfig* config = f->configs_.find(c);
                         if (!config) {
                           glx::raise_error(d, kX_GLXCreatePixmap, kGLXBadFBConfig, 0);
                           return 0;
                         }
                         return f->create_pixmap(d, *config, p, kX_GLXCreatePixmap);
                       },
                       this};
  t.glXDestroyGLXPixmap = {[](void* s, Display* d, GLXPixmap p) {
                             static_cast<GlxFrontend*>(s)->destroy_pixmap(d, p,
                                                                          kX_GLXDestroyGLXPixmap);
                           },
                           this};
  t.glXDestroyPixmap = {[](void* s, Display* d, GLXPixmap p) {
                          static_cast<GlxFrontend*>(s)->destroy_pixmap(d, p, kX_GLXDestroyPixmap);
                        },
                        this};
}

}  // namespace tessera::pack
