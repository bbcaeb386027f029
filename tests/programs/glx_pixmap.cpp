// tessera-glx-pixmap: GL drawing into a GLX pixmap, and the X pixmap's contents read back
// with XGetImage, as a program that renders off-screen the GLX 1.0 way (or 1.3's
// glXCreatePixmap) and then copies the pixmap around with X sees them. The picture is
// depth-tested overlapping quads (the depth buffer matters) and a corner marker (so is the
// orientation).
//
//   tessera-glx-pixmap --out FILE.png [--fbconfig] [--done finish|waitgl|flush|swap|release]
//                      [--double] [--size WxH]
//   tessera-glx-pixmap --out FILE.png --egl [--size WxH]
//
// --done says how the program tells GL the picture is finished before it reads the pixmap.
// --double asks for a double-buffered visual (whose pixmap Mesa fills at a swap only).
// --egl draws the same picture into an EGL pixmap surface (desktop GL, eglWaitClient).
// After the read, a second picture is drawn, a glXSwapBuffers of the pixmap must not change
// what GL reads back (GLX: a swap of a pixmap is ignored), and glXQueryDrawable must give
// the pixmap's size. Exit status 0 only when all of it holds.

#include <EGL/egl.h>
#include <GL/gl.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "png_io.h"

namespace {

[[noreturn]] void fail(const std::string& why) {
  std::fprintf(stderr, "tessera-glx-pixmap: %s\n", why.c_str());
  std::exit(1);
}

void quad(float x0, float y0, float x1, float y1, float z) {
  glBegin(GL_QUADS);
  glVertex3f(x0, y0, z);
  glVertex3f(x1, y0, z);
  glVertex3f(x1, y1, z);
  glVertex3f(x0, y1, z);
  glEnd();
}

void draw_picture() {
  glClearColor(0.1f, 0.1f, 0.3f, 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glColor3f(0.9f, 0.2f, 0.1f);
  quad(-0.8f, -0.8f, 0.3f, 0.3f, 0.2f);
  // Drawn later but behind: the depth test keeps the red quad in front where they overlap.
  glColor3f(0.1f, 0.8f, 0.2f);
  quad(-0.3f, -0.3f, 0.8f, 0.8f, 0.5f);
  glDisable(GL_DEPTH_TEST);
  // Top left corner marker: a flipped picture moves it.
  glColor3f(1.0f, 1.0f, 0.0f);
  quad(-1.0f, 0.75f, -0.75f, 1.0f, 0.0f);
}

// The pixmap's pixels as X has them, top row first.
tessera::png::Image read_pixmap(Display* dpy, Pixmap pm, Visual* visual, int w, int h) {
  XImage* img = XGetImage(dpy, pm, 0, 0, unsigned(w), unsigned(h), AllPlanes, ZPixmap);
  if (!img) fail("XGetImage of the pixmap failed");
  auto shape = [](unsigned long mask, int* shift, int* bits) {
    *shift = *bits = 0;
    while (mask && !(mask & 1)) mask >>= 1, ++*shift;
    while (mask & 1) mask >>= 1, ++*bits;
  };
  const unsigned long masks[3] = {visual->red_mask, visual->green_mask, visual->blue_mask};
  int shifts[3], bits[3];
  for (int c = 0; c < 3; ++c) shape(masks[c], &shifts[c], &bits[c]);
  tessera::png::Image out{uint32_t(w), uint32_t(h)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      unsigned long v = XGetPixel(img, x, y);
      uint8_t* p = out.pixel(uint32_t(x), uint32_t(y));
      for (int c = 0; c < 3; ++c) {
        unsigned long part = (v & masks[c]) >> shifts[c];
        p[c] = uint8_t(bits[c] >= 8 ? part >> (bits[c] - 8) : part * 255 / ((1ul << bits[c]) - 1));
      }
      p[3] = 255;
    }
  XDestroyImage(img);
  return out;
}

std::vector<uint8_t> read_gl(int w, int h) {
  std::vector<uint8_t> px(size_t(w) * size_t(h) * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
  return px;
}

// The EGL way: a pixmap surface of a config with EGL_PIXMAP_BIT, the X pixmap of its native
// visual's depth, and eglWaitClient before X reads the pixmap.
int run_egl(Display* dpy, int w, int h, const std::string& out) {
  EGLDisplay ed = eglGetDisplay(reinterpret_cast<EGLNativeDisplayType>(dpy));
  if (ed == EGL_NO_DISPLAY || !eglInitialize(ed, nullptr, nullptr)) fail("no EGL display");
  const EGLint cattr[] = {EGL_SURFACE_TYPE,
                          EGL_PIXMAP_BIT,
                          EGL_RENDERABLE_TYPE,
                          EGL_OPENGL_BIT,
                          EGL_RED_SIZE,
                          8,
                          EGL_DEPTH_SIZE,
                          16,
                          EGL_NONE};
  EGLConfig configs[64];
  EGLint n = 0;
  if (!eglChooseConfig(ed, cattr, configs, 64, &n) || n < 1)
    fail("no EGL config with EGL_PIXMAP_BIT");
  // The first config whose visual has the screen's depth (the pixmap must have it).
  XVisualInfo* vi = nullptr;
  EGLConfig config = nullptr;
  for (EGLint i = 0; i < n && !vi; ++i) {
    EGLint id = 0;
    eglGetConfigAttrib(ed, configs[i], EGL_NATIVE_VISUAL_ID, &id);
    XVisualInfo want{};
    want.visualid = VisualID(id);
    int m = 0;
    vi = XGetVisualInfo(dpy, VisualIDMask, &want, &m);
    if (vi && vi->depth != DefaultDepth(dpy, DefaultScreen(dpy))) {
      XFree(vi);
      vi = nullptr;
    }
    if (vi) config = configs[i];
  }
  if (!vi) fail("no EGL_PIXMAP_BIT config has a visual of the screen's depth");
  Pixmap pm =
      XCreatePixmap(dpy, DefaultRootWindow(dpy), unsigned(w), unsigned(h), unsigned(vi->depth));
  EGLSurface surf =
      eglCreatePixmapSurface(ed, config, static_cast<EGLNativePixmapType>(pm), nullptr);
  if (surf == EGL_NO_SURFACE) fail("eglCreatePixmapSurface failed");
  eglBindAPI(EGL_OPENGL_API);
  EGLContext ctx = eglCreateContext(ed, config, EGL_NO_CONTEXT, nullptr);
  if (ctx == EGL_NO_CONTEXT || !eglMakeCurrent(ed, surf, surf, ctx))
    fail("no current EGL context on the pixmap surface");
  EGLint qw = 0, qh = 0;
  eglQuerySurface(ed, surf, EGL_WIDTH, &qw);
  eglQuerySurface(ed, surf, EGL_HEIGHT, &qh);
  if (qw != w || qh != h)
    fail("eglQuerySurface gives " + std::to_string(qw) + "x" + std::to_string(qh));
  glViewport(0, 0, w, h);
  draw_picture();
  eglWaitClient();
  tessera::png::Image img = read_pixmap(dpy, pm, vi->visual, w, h);
  std::string error;
  if (!tessera::png::write(out, img, tessera::png::Channels::kRgb, &error)) fail(error);
  eglMakeCurrent(ed, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(ed, ctx);
  eglDestroySurface(ed, surf);
  eglTerminate(ed);
  XFreePixmap(dpy, pm);
  XFree(vi);
  XCloseDisplay(dpy);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out, done = "finish";
  bool use_fbconfig = false, double_buffered = false, use_egl = false;
  int w = 96, h = 64;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--done" && i + 1 < argc) {
      done = argv[++i];
    } else if (a == "--egl") {
      use_egl = true;
    } else if (a == "--double") {
      double_buffered = true;
    } else if (a == "--fbconfig") {
      use_fbconfig = true;
    } else if (a == "--size" && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%dx%d", &w, &h) != 2 || w < 1 || h < 1) fail("bad --size");
    } else {
      fail("unknown argument " + a);
    }
  }
  if (out.empty()) fail("--out FILE.png is needed");
  if (done != "finish" && done != "waitgl" && done != "flush" && done != "swap" &&
      done != "release")
    fail("--done is finish, waitgl, flush, swap or release");

  Display* dpy = XOpenDisplay(nullptr);
  if (!dpy) fail("cannot open the X display");
  if (use_egl) return run_egl(dpy, w, h, out);
  const int screen = DefaultScreen(dpy);
  // Single-buffered, as pixmap programs ask: Mesa's own GLX gives a double-buffered
  // visual's pixmap its back buffer only at a swap (measured on Debian 12's Mesa 22.3).
  int vattr[] = {GLX_RGBA, GLX_RED_SIZE,   8,  GLX_GREEN_SIZE, 8,   GLX_BLUE_SIZE,
                 8,        GLX_DEPTH_SIZE, 16, None,           None};
  if (double_buffered) vattr[9] = GLX_DOUBLEBUFFER;
  XVisualInfo* vi = glXChooseVisual(dpy, screen, vattr);
  if (!vi) fail("no RGB visual with a depth buffer");
  GLXFBConfig config = nullptr;
  if (use_fbconfig) {
    const int cattr[] = {GLX_DRAWABLE_TYPE,
                         GLX_PIXMAP_BIT,
                         GLX_RENDER_TYPE,
                         GLX_RGBA_BIT,
                         GLX_RED_SIZE,
                         8,
                         GLX_DEPTH_SIZE,
                         16,
                         GLX_DOUBLEBUFFER,
                         False,
                         None};
    int n = 0;
    GLXFBConfig* configs = glXChooseFBConfig(dpy, screen, cattr, &n);
    if (!configs || n < 1) fail("no FBConfig with GLX_PIXMAP_BIT");
    // The pixmap has the config's visual's depth, and its pixels that visual's layout: the
    // first config with a visual of the screen's depth (Mesa lists 10-bit ones, with none,
    // first).
    XFree(vi);
    vi = nullptr;
    for (int i = 0; i < n && !vi; ++i) {
      vi = glXGetVisualFromFBConfig(dpy, configs[i]);
      if (vi && vi->depth != DefaultDepth(dpy, screen)) {
        XFree(vi);
        vi = nullptr;
      }
      if (vi) config = configs[i];
    }
    XFree(configs);
    if (!vi) fail("no GLX_PIXMAP_BIT FBConfig has a visual of the screen's depth");
  }
  Pixmap pm =
      XCreatePixmap(dpy, RootWindow(dpy, screen), unsigned(w), unsigned(h), unsigned(vi->depth));
  GLXDrawable drawable;
  GLXContext ctx;
  if (use_fbconfig) {
    drawable = glXCreatePixmap(dpy, config, pm, nullptr);
    ctx = glXCreateNewContext(dpy, config, GLX_RGBA_TYPE, nullptr, True);
  } else {
    drawable = glXCreateGLXPixmap(dpy, vi, pm);
    ctx = glXCreateContext(dpy, vi, nullptr, True);
  }
  if (!drawable || !ctx) fail("no GLX pixmap or no context");
  if (!glXMakeCurrent(dpy, drawable, ctx)) fail("glXMakeCurrent on the GLX pixmap failed");

  unsigned qw = 0, qh = 0;
  glXQueryDrawable(dpy, drawable, GLX_WIDTH, &qw);
  glXQueryDrawable(dpy, drawable, GLX_HEIGHT, &qh);
  if (int(qw) != w || int(qh) != h)
    fail("glXQueryDrawable gives " + std::to_string(qw) + "x" + std::to_string(qh) + " for a " +
         std::to_string(w) + "x" + std::to_string(h) + " pixmap");

  glViewport(0, 0, w, h);
  draw_picture();
  const std::vector<uint8_t> drawn = read_gl(w, h);
  if (done == "finish") glFinish();
  if (done == "waitgl") glXWaitGL();
  if (done == "flush") glFlush();
  if (done == "swap") glXSwapBuffers(dpy, drawable);
  if (done == "release") glXMakeCurrent(dpy, None, nullptr);

  tessera::png::Image img = read_pixmap(dpy, pm, vi->visual, w, h);
  std::string error;
  if (!tessera::png::write(out, img, tessera::png::Channels::kRgb, &error)) fail(error);

  if (done == "release" && !glXMakeCurrent(dpy, drawable, ctx)) fail("glXMakeCurrent again failed");
  // A swap of a pixmap leaves GL's buffers as they are.
  glXSwapBuffers(dpy, drawable);
  if (read_gl(w, h) != drawn) fail("glXSwapBuffers of the pixmap changed its pixels");

  glXMakeCurrent(dpy, None, nullptr);
  glXDestroyContext(dpy, ctx);
  if (use_fbconfig)
    glXDestroyPixmap(dpy, drawable);
  else
    glXDestroyGLXPixmap(dpy, drawable);
  XFreePixmap(dpy, pm);
  XFree(vi);
  XCloseDisplay(dpy);
  return 0;
}
