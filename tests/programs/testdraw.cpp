// tessera-testdraw: a deterministic OpenGL 1.x program for the integration tests.
//
// It draws the same picture on every run (no clock, no random numbers; frame k of N depends
// only on k), reads back the back buffer and writes it as a PNG, so a run through the faker
// can be compared bit for bit with a direct run. The scene is chosen to exercise the parts
// of the API a faker most easily gets wrong: client memory whose size must be computed from
// GL state (vertex arrays, element indices, pixel unpack alignment, bitmap and image data,
// list names), display lists calling other lists, texture upload, and state that changes
// how later commands behave (blend, scissor, depth, shading).
//
//   tessera-testdraw [--out FILE.png] [--frames N] [--size WxH] [--fbconfig] [--samples N]
//
// --samples N asks glXChooseFBConfig for a multisample config of at least N samples (and
// implies --fbconfig); the program fails unless GL_SAMPLES then says it has them.
//
// --scene perf draws instead a scene whose counts are known exactly (vertices per primitive
// mode and kind of draw, texture and buffer bytes, display lists), for the perf SPU's test;
// the numbers are in perf_scene() and tests/integration/test_perf.sh.
//
// --scene queries sets state (enables, per-unit texture enables, current values, client
// arrays, pixel store, through glPushAttrib/glPopAttrib and display lists) and prints what
// glIsEnabled and glGet* answer, one line each, for a comparison with a direct run; with
// --perf-dump (only under the faker) it asks the perf SPU for a row before and after the
// queries a wall answers itself, and after queries a server must answer
// (tests/integration/test_wall_queries.sh).
//
// Exit status 0 on success; 1 on a GL error, an X/GLX failure or a bad argument.
// GL 1.5 buffer objects are called directly: libGL exports them, as every program expects.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glx.h>
#include <GL/tessera_cr.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "png_io.h"

namespace {

struct Options {
  std::string out;
  int frames = 1;
  int width = 256;
  int height = 256;
  bool fbconfig = false;
  int samples = 0;
  // "basic" leaves out pixel transfer (textures, glDrawPixels, glBitmap), so the scene can be
  // drawn through a stream that does not carry images yet.
  bool basic = false;
  bool perf = false;
  bool queries = false;
  bool perf_dump = false;
};

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "tessera-testdraw: %s\n", message.c_str());
  std::exit(1);
}

[[noreturn]] void usage(const std::string& message) {
  if (!message.empty()) std::fprintf(stderr, "tessera-testdraw: %s\n", message.c_str());
  std::fprintf(stderr,
               "usage: tessera-testdraw [--out FILE.png] [--frames N] [--size WxH] "
               "[--fbconfig] [--samples N] [--scene full|basic|perf|queries] [--perf-dump]\n");
  std::exit(message.empty() ? 0 : 1);
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string_view arg(argv[i]);
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(std::string(arg) + " needs a value");
      return argv[++i];
    };
    if (arg == "--out") {
      o.out = value();
    } else if (arg == "--frames") {
      std::string v = value();
      char* end = nullptr;
      long n = std::strtol(v.c_str(), &end, 10);
      if (*end || n < 1 || n > 100000) usage("--frames wants a count >= 1, got '" + v + "'");
      o.frames = static_cast<int>(n);
    } else if (arg == "--size") {
      std::string v = value();
      unsigned w = 0, h = 0;
      char tail = 0;
      if (std::sscanf(v.c_str(), "%ux%u%c", &w, &h, &tail) != 2 || w < 16 || h < 16 || w > 4096 ||
          h > 4096) {
        usage("--size wants WxH between 16 and 4096, got '" + v + "'");
      }
      o.width = static_cast<int>(w);
      o.height = static_cast<int>(h);
    } else if (arg == "--scene") {
      std::string v = value();
      if (v != "full" && v != "basic" && v != "perf" && v != "queries")
        usage("--scene wants full, basic, perf or queries, got '" + v + "'");
      o.basic = v == "basic";
      o.perf = v == "perf";
      o.queries = v == "queries";
    } else if (arg == "--perf-dump") {
      o.perf_dump = true;
    } else if (arg == "--fbconfig") {
      o.fbconfig = true;
    } else if (arg == "--samples") {
      std::string v = value();
      char* end = nullptr;
      long n = std::strtol(v.c_str(), &end, 10);
      if (*end || n < 1 || n > 32) usage("--samples wants a count from 1 to 32, got '" + v + "'");
      o.samples = static_cast<int>(n);
      o.fbconfig = true;
    } else if (arg == "-h" || arg == "--help") {
      usage("");
    } else {
      usage("unknown argument '" + std::string(arg) + "'");
    }
  }
  return o;
}

const char* gl_error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_STACK_OVERFLOW:
      return "GL_STACK_OVERFLOW";
    case GL_STACK_UNDERFLOW:
      return "GL_STACK_UNDERFLOW";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default:
      return "unknown GL error";
  }
}

// Drains the error queue: a faker that forwards a call with wrong arguments usually shows up
// here first, long before the picture is compared.
void check_gl(const char* where) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  std::string message = std::string("GL error after ") + where + ":";
  for (int n = 0; e != GL_NO_ERROR && n < 16; ++n, e = glGetError()) {
    char buf[64];
    std::snprintf(buf, sizeof buf, " %s (0x%04x)", gl_error_name(e), e);
    message += buf;
  }
  fail(message);
}

// --- X window and GLX context --------------------------------------------------------------

struct GlWindow {
  Display* dpy = nullptr;
  ::Window win = 0;
  Colormap cmap = 0;
  GLXContext ctx = nullptr;
  GLXWindow glx_win = 0;  // only with --fbconfig
  GLXDrawable drawable = 0;
};

int on_x_error(Display* dpy, XErrorEvent* e) {
  char text[256];
  XGetErrorText(dpy, e->error_code, text, sizeof text);
  std::fprintf(stderr, "tessera-testdraw: X error: %s (request %d.%d)\n", text, e->request_code,
               e->minor_code);
  std::exit(1);
}

::Window create_x_window(Display* dpy, XVisualInfo* vi, int width, int height, Colormap* cmap) {
  ::Window root = RootWindow(dpy, vi->screen);
  *cmap = XCreateColormap(dpy, root, vi->visual, AllocNone);
  XSetWindowAttributes attrs;
  std::memset(&attrs, 0, sizeof attrs);
  attrs.colormap = *cmap;
  attrs.border_pixel = 0;
  attrs.event_mask = StructureNotifyMask | ExposureMask;
  ::Window win = XCreateWindow(dpy, root, 0, 0, width, height, 0, vi->depth, InputOutput,
                               vi->visual, CWColormap | CWBorderPixel | CWEventMask, &attrs);
  XStoreName(dpy, win, "tessera-testdraw");
  // A fixed size tells a window manager, if one runs, not to resize us: the picture is
  // compared pixel for pixel.
  XSizeHints hints;
  std::memset(&hints, 0, sizeof hints);
  hints.flags = PMinSize | PMaxSize;
  hints.min_width = hints.max_width = width;
  hints.min_height = hints.max_height = height;
  XSetWMNormalHints(dpy, win, &hints);
  XMapWindow(dpy, win);
  for (XEvent ev;;) {
    XNextEvent(dpy, &ev);
    if (ev.type == MapNotify && ev.xmap.window == win) break;
  }
  return win;
}

GlWindow open_window(const Options& o) {
  GlWindow w;
  w.dpy = XOpenDisplay(nullptr);
  if (!w.dpy) {
    const char* name = std::getenv("DISPLAY");
    fail(std::string("cannot open X display '") + (name ? name : "") + "'");
  }
  XSetErrorHandler(on_x_error);
  int screen = DefaultScreen(w.dpy);
  int major = 0, minor = 0;
  if (!glXQueryVersion(w.dpy, &major, &minor)) fail("the X server has no GLX extension");

  if (!o.fbconfig) {
    int attribs[] = {
        GLX_RGBA, GLX_DOUBLEBUFFER, GLX_RED_SIZE, 8,   GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE,
        8,        GLX_DEPTH_SIZE,   16,           None};
    XVisualInfo* vi = glXChooseVisual(w.dpy, screen, attribs);
    if (!vi) fail("glXChooseVisual found no double-buffered RGB visual with depth");
    w.ctx = glXCreateContext(w.dpy, vi, nullptr, True);
    if (!w.ctx) fail("glXCreateContext failed");
    w.win = create_x_window(w.dpy, vi, o.width, o.height, &w.cmap);
    XFree(vi);
    w.drawable = w.win;
    if (!glXMakeCurrent(w.dpy, w.drawable, w.ctx)) fail("glXMakeCurrent failed");
  } else {
    if (major < 1 || (major == 1 && minor < 3)) fail("--fbconfig needs GLX 1.3");
    std::vector<int> attribs = {GLX_X_RENDERABLE,  True,
                                GLX_DRAWABLE_TYPE, GLX_WINDOW_BIT,
                                GLX_RENDER_TYPE,   GLX_RGBA_BIT,
                                GLX_X_VISUAL_TYPE, GLX_TRUE_COLOR,
                                GLX_DOUBLEBUFFER,  True,
                                GLX_RED_SIZE,      8,
                                GLX_GREEN_SIZE,    8,
                                GLX_BLUE_SIZE,     8,
                                GLX_DEPTH_SIZE,    16};
    if (o.samples) attribs.insert(attribs.end(), {GLX_SAMPLE_BUFFERS, 1, GLX_SAMPLES, o.samples});
    attribs.push_back(None);
    int count = 0;
    GLXFBConfig* configs = glXChooseFBConfig(w.dpy, screen, attribs.data(), &count);
    if (!configs || count == 0) fail("glXChooseFBConfig found no matching config");
    GLXFBConfig config = configs[0];
    XFree(configs);
    XVisualInfo* vi = glXGetVisualFromFBConfig(w.dpy, config);
    if (!vi) fail("glXGetVisualFromFBConfig returned no visual");
    w.ctx = glXCreateNewContext(w.dpy, config, GLX_RGBA_TYPE, nullptr, True);
    if (!w.ctx) fail("glXCreateNewContext failed");
    w.win = create_x_window(w.dpy, vi, o.width, o.height, &w.cmap);
    XFree(vi);
    w.glx_win = glXCreateWindow(w.dpy, config, w.win, nullptr);
    if (!w.glx_win) fail("glXCreateWindow failed");
    w.drawable = w.glx_win;
    if (!glXMakeContextCurrent(w.dpy, w.drawable, w.drawable, w.ctx)) {
      fail("glXMakeContextCurrent failed");
    }
    GLint samples = 0;
    glGetIntegerv(GL_SAMPLES, &samples);
    if (samples < o.samples)
      fail("asked for " + std::to_string(o.samples) + " samples, GL_SAMPLES says " +
           std::to_string(samples));
  }
  return w;
}

void close_window(GlWindow& w) {
  if (w.glx_win) {
    glXMakeContextCurrent(w.dpy, None, None, nullptr);
    glXDestroyWindow(w.dpy, w.glx_win);
  } else {
    glXMakeCurrent(w.dpy, None, nullptr);
  }
  glXDestroyContext(w.dpy, w.ctx);
  XDestroyWindow(w.dpy, w.win);
  XFreeColormap(w.dpy, w.cmap);
  XCloseDisplay(w.dpy);
}

// --- Scene ---------------------------------------------------------------------------------

struct Resources {
  GLuint texture = 0;
  GLuint lists = 0;  // lists, lists+1: quad, pair-of-quads; lists+2..+4: glCallLists glyphs;
                     // lists+5: an inset with its own viewport and scissor box;
                     // lists+6: glCallLists of three glyph lists, inside a list
};

constexpr int kTexSize = 64;

Resources create_resources(bool basic, int width, int height) {
  Resources r;
  // Checkerboard with 8-texel squares; NEAREST filtering keeps the result exact.
  std::vector<uint8_t> checker(kTexSize * kTexSize * 4);
  for (int y = 0; y < kTexSize; ++y) {
    for (int x = 0; x < kTexSize; ++x) {
      uint8_t* p = &checker[(y * kTexSize + x) * 4];
      bool on = ((x / 8) + (y / 8)) % 2 == 0;
      p[0] = on ? 240 : 30;
      p[1] = on ? 220 : 60;
      p[2] = on ? 40 : 200;
      p[3] = 255;
    }
  }
  if (!basic) {
    glGenTextures(1, &r.texture);
    glBindTexture(GL_TEXTURE_2D, r.texture);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, kTexSize, kTexSize, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 checker.data());
    glBindTexture(GL_TEXTURE_2D, 0);
  }

  r.lists = glGenLists(7);
  glNewList(r.lists, GL_COMPILE);
  glBegin(GL_QUADS);
  glColor3f(0.9f, 0.3f, 0.3f);
  glVertex2f(-0.08f, -0.08f);
  glColor3f(0.3f, 0.9f, 0.3f);
  glVertex2f(0.08f, -0.08f);
  glColor3f(0.3f, 0.3f, 0.9f);
  glVertex2f(0.08f, 0.08f);
  glColor3f(0.9f, 0.9f, 0.9f);
  glVertex2f(-0.08f, 0.08f);
  glEnd();
  glEndList();
  // Nested: the outer list replays the inner one twice with transforms in between.
  glNewList(r.lists + 1, GL_COMPILE);
  glPushMatrix();
  glCallList(r.lists);
  glTranslatef(0.2f, 0.0f, 0.0f);
  glRotatef(30.0f, 0.0f, 0.0f, 1.0f);
  glCallList(r.lists);
  glPopMatrix();
  glEndList();
  // Three small glyph lists for glCallLists, each ending with a translation to the next cell.
  for (int i = 0; i < 3; ++i) {
    glNewList(r.lists + 2 + i, GL_COMPILE);
    glBegin(GL_TRIANGLES);
    glColor3ub(static_cast<GLubyte>(80 * i + 60), 200, static_cast<GLubyte>(220 - 70 * i));
    glVertex2f(0.0f, 0.0f);
    glVertex2f(0.06f, 0.0f);
    glVertex2f(0.03f, 0.04f + 0.02f * i);
    glEnd();
    glTranslatef(0.08f, 0.0f, 0.0f);
    glEndList();
  }
  if (!basic) {
    // A list that sets the viewport and scissor box itself (window coordinates the wall must
    // offset per tile as the list reaches each server): an inset across the window's centre.
    GLint x = width / 2 - 40, y = height / 2 - 30;
    glNewList(r.lists + 5, GL_COMPILE);
    glViewport(x, y, 80, 60);
    glScissor(x + 4, y + 4, 72, 52);
    glEnable(GL_SCISSOR_TEST);
    glClearColor(0.3f, 0.2f, 0.1f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glMatrixMode(GL_MODELVIEW);
    glPushMatrix();
    glLoadIdentity();
    glScalef(6.0f, 6.0f, 1.0f);
    glCallList(r.lists);
    glPopMatrix();
    glDisable(GL_SCISSOR_TEST);
    glEndList();
    // glCallLists compiled into a list: which lists run depends on the glListBase in force
    // when this one is called, and their translations stay in force after it.
    static const GLubyte kRow[] = {0, 1, 2};
    glNewList(r.lists + 6, GL_COMPILE);
    glCallLists(sizeof kRow, GL_UNSIGNED_BYTE, kRow);
    glEndList();
  }
  check_gl("creating the texture and display lists");
  return r;
}

void draw_immediate(int frame) {
  glShadeModel(GL_SMOOTH);
  glPushMatrix();
  glTranslatef(-0.55f, 0.55f, 0.0f);
  glRotatef(static_cast<float>(frame * 9), 0.0f, 0.0f, 1.0f);
  glBegin(GL_TRIANGLES);
  glColor3f(1.0f, 0.0f, 0.0f);
  glVertex3f(-0.3f, -0.25f, 0.0f);
  glColor3f(0.0f, 1.0f, 0.0f);
  glVertex3f(0.3f, -0.25f, 0.0f);
  glColor3f(0.0f, 0.0f, 1.0f);
  glVertex3f(0.0f, 0.3f, 0.0f);
  glColor4ub(255, 255, 0, 255);
  glVertex2f(-0.35f, 0.3f);
  glColor4ub(0, 255, 255, 255);
  glVertex2f(-0.2f, 0.3f);
  glColor4ub(255, 0, 255, 255);
  glVertex2f(-0.275f, 0.4f);
  glEnd();
  glPopMatrix();

  // Flat shading on a fan, so the last vertex colour rule is exercised too.
  glShadeModel(GL_FLAT);
  glBegin(GL_TRIANGLE_FAN);
  const float cx = -0.2f, cy = 0.85f;
  glColor3f(1.0f, 1.0f, 1.0f);
  glVertex2f(cx, cy);
  for (int i = 0; i <= 6; ++i) {
    static const float kDx[7] = {0.1f, 0.05f, -0.05f, -0.1f, -0.05f, 0.05f, 0.1f};
    static const float kDy[7] = {0.0f, 0.087f, 0.087f, 0.0f, -0.087f, -0.087f, 0.0f};
    glColor3f(i / 6.0f, 1.0f - i / 6.0f, 0.5f);
    glVertex2f(cx + kDx[i], cy + kDy[i]);
  }
  glEnd();
  glShadeModel(GL_SMOOTH);
}

void draw_arrays(int frame) {
  // Tightly packed float positions and byte colours: the faker must size each array from
  // its own type and component count.
  static const GLfloat kStrip[] = {0.1f, 0.45f, 0.0f, 0.45f, 0.45f, 0.0f,
                                   0.1f, 0.85f, 0.0f, 0.45f, 0.85f, 0.0f};
  static const GLubyte kStripColors[] = {255, 0, 0,   255, 0,   255, 0,   255,
                                         0,   0, 255, 255, 255, 255, 255, 255};
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(3, GL_FLOAT, 0, kStrip);
  glColorPointer(4, GL_UNSIGNED_BYTE, 0, kStripColors);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);

  // The arrays on the client attribute stack: what changes inside a push comes back at the
  // pop (the colour array disabled again, the vertex pointer the strip's), and
  // glPushClientAttribDefaultEXT starts from GL's initial arrays: none enabled, so its draw
  // draws nothing.
  static const GLfloat kElsewhere[] = {-0.9f, 0.9f, -0.5f, 0.9f, -0.9f, 0.5f, -0.5f, 0.5f};
  static const auto push_default = reinterpret_cast<PFNGLPUSHCLIENTATTRIBDEFAULTEXTPROC>(
      glXGetProcAddress(reinterpret_cast<const GLubyte*>("glPushClientAttribDefaultEXT")));
  glDisableClientState(GL_COLOR_ARRAY);
  glPushClientAttrib(GL_CLIENT_VERTEX_ARRAY_BIT);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(2, GL_FLOAT, 0, kElsewhere);
  glPopClientAttrib();
  if (push_default) {
    push_default(GL_CLIENT_VERTEX_ARRAY_BIT);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    glPopClientAttrib();
  }
  glColor3f(0.2f, 0.8f, 0.9f);
  glPushMatrix();
  glTranslatef(-0.55f, -0.95f, 0.0f);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glPopMatrix();
  glEnableClientState(GL_COLOR_ARRAY);

  // Interleaved with an explicit stride, drawn by index, and the first index moves with the
  // frame number so consecutive frames differ.
  struct Vertex {
    GLfloat x, y;
    GLfloat r, g, b;
  };
  static const Vertex kHex[] = {
      {0.75f, 0.65f, 1.0f, 1.0f, 1.0f}, {0.95f, 0.65f, 1.0f, 0.2f, 0.2f},
      {0.85f, 0.82f, 1.0f, 1.0f, 0.2f}, {0.65f, 0.82f, 0.2f, 1.0f, 0.2f},
      {0.55f, 0.65f, 0.2f, 1.0f, 1.0f}, {0.65f, 0.48f, 0.2f, 0.2f, 1.0f},
      {0.85f, 0.48f, 1.0f, 0.2f, 1.0f},
  };
  glVertexPointer(2, GL_FLOAT, sizeof(Vertex), &kHex[0].x);
  glColorPointer(3, GL_FLOAT, sizeof(Vertex), &kHex[0].r);
  GLushort fan[18];
  for (int i = 0; i < 6; ++i) {
    fan[i * 3] = 0;
    fan[i * 3 + 1] = static_cast<GLushort>(1 + (i + frame) % 6);
    fan[i * 3 + 2] = static_cast<GLushort>(1 + (i + frame + 1) % 6);
  }
  // Leave one triangle out so the rotation is visible.
  glDrawElements(GL_TRIANGLES, 15, GL_UNSIGNED_SHORT, fan);

  // Byte indices into the strip arrays again, drawn as a small offset copy.
  static const GLubyte kQuadIndices[] = {0, 1, 2, 2, 1, 3};
  glVertexPointer(3, GL_FLOAT, 0, kStrip);
  glColorPointer(4, GL_UNSIGNED_BYTE, 0, kStripColors);
  glPushMatrix();
  glTranslatef(0.45f, -0.4f, 0.0f);
  glScalef(0.5f, 0.5f, 1.0f);
  glDrawElements(GL_TRIANGLES, 6, GL_UNSIGNED_BYTE, kQuadIndices);
  glPopMatrix();

  // The same strip from buffer objects: the arrays are offsets into a vertex buffer, and the
  // indices once an offset into an element buffer and once in client memory.
  static GLuint buffers[2] = {0, 0};
  if (!buffers[0]) {
    glGenBuffers(2, buffers);
    glBindBuffer(GL_ARRAY_BUFFER, buffers[0]);
    glBufferData(GL_ARRAY_BUFFER, sizeof kStrip + sizeof kStripColors, nullptr, GL_STATIC_DRAW);
    glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof kStrip, kStrip);
    glBufferSubData(GL_ARRAY_BUFFER, sizeof kStrip, sizeof kStripColors, kStripColors);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers[1]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof kQuadIndices, kQuadIndices, GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  }
  glBindBuffer(GL_ARRAY_BUFFER, buffers[0]);
  glVertexPointer(3, GL_FLOAT, 0, nullptr);
  glColorPointer(4, GL_UNSIGNED_BYTE, 0, reinterpret_cast<const void*>(sizeof kStrip));
  glPushMatrix();
  glTranslatef(-0.35f, 0.1f, 0.0f);
  glScalef(0.4f, 0.4f, 1.0f);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers[1]);
  glDrawElements(GL_TRIANGLES, 6, GL_UNSIGNED_BYTE, nullptr);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  glTranslatef(0.0f, -0.6f, 0.0f);
  glDrawElements(GL_TRIANGLES, 3, GL_UNSIGNED_BYTE, kQuadIndices + 3);
  glTranslatef(0.5f, 0.0f, 0.0f);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glPopMatrix();
  glBindBuffer(GL_ARRAY_BUFFER, 0);

  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
}

void draw_lists(const Resources& r) {
  glPushMatrix();
  glTranslatef(-0.8f, -0.15f, 0.0f);
  glCallList(r.lists + 1);
  glTranslatef(0.0f, -0.25f, 0.0f);
  glCallList(r.lists + 1);
  glPopMatrix();

  glPushMatrix();
  glTranslatef(-0.9f, -0.55f, 0.0f);
  glListBase(r.lists + 2);
  static const GLubyte kGlyphs[] = {0, 1, 2, 2, 1, 0, 1};
  glCallLists(sizeof kGlyphs, GL_UNSIGNED_BYTE, kGlyphs);
  glListBase(0);
  glPopMatrix();
}

// Big glyphs from the middle of the left edge of the centre to its right, across both tile
// edges of a 2x2 wall, then a quad where their translations leave the origin: on the right.
void draw_glyph_row(const Resources& r) {
  glPushMatrix();
  glTranslatef(-0.3f, -0.05f, 0.0f);
  glScalef(2.5f, 2.5f, 1.0f);
  glListBase(r.lists + 2);
  glCallList(r.lists + 6);
  glListBase(0);
  glColor3f(0.95f, 0.6f, 0.1f);
  glRectf(0.0f, 0.0f, 0.05f, 0.05f);
  glPopMatrix();
}

void draw_texture(const Resources& r, int frame) {
  // A patch changing with the frame, so texture updates between frames are covered.
  uint8_t patch[8 * 8 * 3];
  for (int i = 0; i < 8 * 8; ++i) {
    patch[i * 3] = static_cast<uint8_t>(frame * 40);
    patch[i * 3 + 1] = static_cast<uint8_t>(255 - i * 3);
    patch[i * 3 + 2] = static_cast<uint8_t>(i * 4);
  }
  glBindTexture(GL_TEXTURE_2D, r.texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexSubImage2D(GL_TEXTURE_2D, 0, 8 * (frame % 7), 16, 8, 8, GL_RGB, GL_UNSIGNED_BYTE, patch);
  glEnable(GL_TEXTURE_2D);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  glBegin(GL_QUADS);
  glColor3f(1.0f, 1.0f, 1.0f);
  glTexCoord2f(0.0f, 0.0f);
  glVertex2f(-0.2f, -0.95f);
  glTexCoord2f(2.0f, 0.0f);
  glVertex2f(0.4f, -0.95f);
  glColor3f(0.6f, 0.8f, 1.0f);
  glTexCoord2f(2.0f, 1.5f);
  glVertex2f(0.4f, -0.5f);
  glTexCoord2f(0.0f, 1.5f);
  glVertex2f(-0.2f, -0.5f);
  glEnd();
  glDisable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, 0);
}

void draw_depth() {
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  // The near triangle (eye z 0.5 is NDC -0.5 with this glOrtho) goes first, so the far one
  // only stays behind it if the depth test really runs.
  glBegin(GL_TRIANGLES);
  glColor3f(0.9f, 0.5f, 0.1f);
  glVertex3f(0.5f, -0.75f, 0.5f);
  glVertex3f(0.95f, -0.8f, 0.5f);
  glVertex3f(0.7f, -0.55f, 0.5f);
  glColor3f(0.2f, 0.8f, 0.9f);
  glVertex3f(0.55f, -0.95f, -0.5f);
  glVertex3f(0.95f, -0.95f, -0.5f);
  glVertex3f(0.75f, -0.6f, -0.5f);
  glEnd();
  glDisable(GL_DEPTH_TEST);
}

void draw_blend() {
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glBegin(GL_QUADS);
  glColor4f(1.0f, 1.0f, 1.0f, 0.5f);
  glVertex2f(-0.95f, 0.0f);
  glColor4f(1.0f, 0.5f, 0.0f, 0.25f);
  glVertex2f(0.95f, 0.0f);
  glColor4f(0.0f, 0.5f, 1.0f, 0.75f);
  glVertex2f(0.95f, 0.12f);
  glColor4f(1.0f, 1.0f, 1.0f, 0.5f);
  glVertex2f(-0.95f, 0.12f);
  glEnd();
  glDisable(GL_BLEND);
}

void draw_scissored(int width, int height) {
  glEnable(GL_SCISSOR_TEST);
  // A cleared band, then a large triangle cut to a second, overlapping box.
  glScissor(width / 2, height / 16, width / 16 + 4, height / 3);
  glClearColor(0.3f, 0.1f, 0.4f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glScissor(width * 5 / 8, height / 4, width / 4, height / 8);
  glBegin(GL_TRIANGLES);
  glColor3f(0.1f, 0.9f, 0.5f);
  glVertex2f(-1.0f, -1.0f);
  glColor3f(0.9f, 0.9f, 0.1f);
  glVertex2f(1.0f, -1.0f);
  glColor3f(0.9f, 0.1f, 0.5f);
  glVertex2f(1.0f, 1.0f);
  glEnd();
  glDisable(GL_SCISSOR_TEST);
}

void draw_pixels_and_bitmap(int width, int height) {
  // 37 RGB pixels a row is 111 bytes: with the default alignment of 4 the rows would be
  // padded, so the data only comes out right if the unpack alignment reaches the driver.
  constexpr int kW = 37, kH = 23;
  static std::array<uint8_t, kW* kH* 3> image = [] {
    std::array<uint8_t, kW * kH * 3> a{};
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        uint8_t* p = &a[(y * kW + x) * 3];
        p[0] = static_cast<uint8_t>(x * 255 / (kW - 1));
        p[1] = static_cast<uint8_t>(y * 255 / (kH - 1));
        p[2] = static_cast<uint8_t>(((x ^ y) & 1) ? 255 : 64);
      }
    }
    return a;
  }();
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // From GL's initial raster position, window (0,0), which main() saved on the attribute
  // stack before anything moved it: no glRasterPos ever places this one. A zero-sized
  // glBitmap moves it to the window's centre, so the image crosses every tile edge there.
  glPopAttrib();
  glPushAttrib(GL_CURRENT_BIT);
  glBitmap(0, 0, 0.0f, 0.0f, GLfloat(width / 2 - kW / 2), GLfloat(height / 2 - kH / 2), nullptr);
  glDrawPixels(kW, kH, GL_RGB, GL_UNSIGNED_BYTE, image.data());
  glRasterPos2f(-0.95f, -0.95f);
  glDrawPixels(kW, kH, GL_RGB, GL_UNSIGNED_BYTE, image.data());
  // glPushClientAttribDefaultEXT of the pixel store: GL's alignment of 4 until the pop, so
  // the same picture laid out with padded rows.
  static const auto push_default = reinterpret_cast<PFNGLPUSHCLIENTATTRIBDEFAULTEXTPROC>(
      glXGetProcAddress(reinterpret_cast<const GLubyte*>("glPushClientAttribDefaultEXT")));
  if (push_default) {
    constexpr int kRow = (kW * 3 + 3) / 4 * 4;
    static std::array<uint8_t, kRow* kH> padded = [] {
      std::array<uint8_t, kRow * kH> a{};
      for (int y = 0; y < kH; ++y) std::memcpy(&a[y * kRow], &image[y * kW * 3], kW * 3);
      return a;
    }();
    push_default(GL_CLIENT_PIXEL_STORE_BIT);
    glRasterPos2f(-0.55f, -0.95f);
    glDrawPixels(kW, kH, GL_RGB, GL_UNSIGNED_BYTE, padded.data());
    glPopClientAttrib();
  }

  // An arrow, 12x12, two bytes a row (the low 4 bits of each second byte are padding).
  static const GLubyte kArrow[12 * 2] = {
      0x06, 0x00, 0x06, 0x00, 0x06, 0x00, 0x06, 0x00, 0x06, 0x00, 0x06, 0x00,
      0x06, 0x00, 0xff, 0xf0, 0x7f, 0xe0, 0x3f, 0xc0, 0x1f, 0x80, 0x0f, 0x00,
  };
  glColor3f(1.0f, 1.0f, 0.2f);  // latched as the raster colour by glRasterPos
  glRasterPos2f(-0.95f, -0.75f);
  for (int i = 0; i < 5; ++i) glBitmap(12, 12, 0.0f, 0.0f, 15.0f, 2.0f, kArrow);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
}

void draw_frame(const Resources& r, int frame, int width, int height, bool basic) {
  glViewport(0, 0, width, height);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(-1.0, 1.0, -1.0, 1.0, -1.0, 1.0);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glClearColor(0.1f, 0.1f, 0.15f, 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  draw_scissored(width, height);
  draw_immediate(frame);
  draw_arrays(frame);
  if (!basic) draw_glyph_row(r);
  draw_lists(r);
  if (!basic) {
    glCallList(r.lists + 5);
    glViewport(0, 0, width, height);
    glScissor(0, 0, width, height);
  }
  if (!basic) draw_texture(r, frame);
  draw_depth();
  draw_blend();
  if (!basic) draw_pixels_and_bitmap(width, height);
  check_gl("drawing");
}

// --- The perf scene --------------------------------------------------------------------------

// Tessera's GL_CR_* functions are not in the system libGL: ask for them, as a program would.
template <class F>
F cr_function(const char* name) {
  auto f = reinterpret_cast<F>(glXGetProcAddress(reinterpret_cast<const GLubyte*>(name)));
  if (!f) fail(std::string("glXGetProcAddress(\"") + name + "\") returned NULL");
  return f;
}

// Every frame: 14 immediate-mode vertices (GL_TRIANGLES 6, GL_LINE_STRIP 5, GL_POINTS 3),
// glDrawArrays(GL_TRIANGLE_STRIP, 4) and glDrawElements(GL_TRIANGLES, 6) from client arrays,
// glDrawArraysInstanced(GL_TRIANGLES, 3 vertices, 4 instances) from a buffer object, lists
// called 4 times (list A, a GL_QUADS of 4, twice directly and once through glCallLists with
// list B, a GL_TRIANGLES of 3), subimages of 64 (1D), 192 (2D) and 128 (3D) bytes, 12 bytes
// of glBufferSubData and one glGetError. Before the first frame: images of 256 (1D),
// 3072 (2D) and 8192 (3D) bytes, 2 lists defined, glBufferData of 36 bytes, one glGetError.
// In frame 1 the program asks perf for a dump between the immediate-mode and the array draws.
void perf_scene(const GlWindow& w, const Options& o) {
  auto parameter_i = cr_function<PFNGLCHROMIUMPARAMETERICRPROC>("glChromiumParameteriCR");
  auto parameter_v = cr_function<PFNGLCHROMIUMPARAMETERVCRPROC>("glChromiumParametervCR");
  static const char kToken[] = "testdraw-perf";
  parameter_v(GL_PERF_SET_TOKEN_CR, GL_UNSIGNED_BYTE, sizeof kToken, kToken);

  std::vector<uint8_t> texels(16 * 16 * 8 * 4);
  for (size_t i = 0; i < texels.size(); ++i) texels[i] = static_cast<uint8_t>(i * 7);
  GLuint tex[3];
  glGenTextures(3, tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glBindTexture(GL_TEXTURE_1D, tex[0]);
  glTexImage1D(GL_TEXTURE_1D, 0, GL_RGBA, 64, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels.data());
  glBindTexture(GL_TEXTURE_2D, tex[1]);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB, 32, 32, 0, GL_RGB, GL_UNSIGNED_BYTE, texels.data());
  glBindTexture(GL_TEXTURE_3D, tex[2]);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_RGBA, 16, 16, 8, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels.data());

  GLuint lists = glGenLists(2);
  glNewList(lists, GL_COMPILE);
  glBegin(GL_QUADS);
  glVertex2f(-0.9f, -0.9f);
  glVertex2f(-0.7f, -0.9f);
  glVertex2f(-0.7f, -0.7f);
  glVertex2f(-0.9f, -0.7f);
  glEnd();
  glEndList();
  glNewList(lists + 1, GL_COMPILE);
  glBegin(GL_TRIANGLES);
  glVertex2f(0.7f, 0.7f);
  glVertex2f(0.9f, 0.7f);
  glVertex2f(0.8f, 0.9f);
  glEnd();
  glEndList();

  static const GLfloat kTriangle[9] = {-0.2f, -0.2f, 0.0f, 0.2f, -0.2f, 0.0f, 0.0f, 0.2f, 0.0f};
  GLuint vbo = 0;
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, sizeof kTriangle, kTriangle, GL_STATIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  check_gl("creating the perf scene's textures, lists and buffer");

  static const GLfloat kQuad[8] = {0.3f, -0.9f, 0.5f, -0.9f, 0.3f, -0.7f, 0.5f, -0.7f};
  static const GLushort kIndices[6] = {0, 1, 2, 2, 1, 3};
  static const GLubyte kListOffsets[2] = {0, 1};
  for (int frame = 0; frame < o.frames; ++frame) {
    glViewport(0, 0, o.width, o.height);
    glClearColor(0.0f, 0.0f, 0.1f * frame, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);

    glTexSubImage1D(GL_TEXTURE_1D, 0, 8, 16, GL_RGBA, GL_UNSIGNED_BYTE, texels.data() + frame);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 4, 4, 8, 8, GL_RGB, GL_UNSIGNED_BYTE, texels.data() + frame);
    glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, 4, 4, 2, GL_RGBA, GL_UNSIGNED_BYTE,
                    texels.data() + frame);
    GLfloat moved[3] = {0.1f * frame, 0.0f, 0.0f};
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof moved, moved);
    glBindBuffer(GL_ARRAY_BUFFER, 0);

    glBegin(GL_TRIANGLES);
    for (int i = 0; i < 6; ++i) glVertex3f(-0.5f + 0.1f * i, (i % 3) * 0.1f, 0.0f);
    glEnd();
    glBegin(GL_LINE_STRIP);
    for (int i = 0; i < 5; ++i) glVertex2f(-0.9f + 0.1f * i, 0.5f + 0.05f * (i % 2));
    glEnd();
    glBegin(GL_POINTS);
    for (int i = 0; i < 3; ++i) glVertex2f(0.6f + 0.1f * i, -0.5f);
    glEnd();
    if (frame == 1) parameter_i(GL_PERF_DUMP_COUNTERS_CR, 0);

    glEnableClientState(GL_VERTEX_ARRAY);
    glVertexPointer(2, GL_FLOAT, 0, kQuad);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    glDrawElements(GL_TRIANGLES, 6, GL_UNSIGNED_SHORT, kIndices);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glVertexPointer(3, GL_FLOAT, 0, nullptr);
    glDrawArraysInstanced(GL_TRIANGLES, 0, 3, 4);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glDisableClientState(GL_VERTEX_ARRAY);

    glCallList(lists);
    glCallList(lists);
    glListBase(lists);
    glCallLists(2, GL_UNSIGNED_BYTE, kListOffsets);
    glListBase(0);
    check_gl("drawing the perf scene");
    glXSwapBuffers(w.dpy, w.drawable);
  }
  std::printf("tessera-testdraw: perf scene, %d frames\n", o.frames);
  std::fflush(stdout);
}

// --- The queries scene -----------------------------------------------------------------------

// Every answer is kept as text and printed after the queries, so that printing costs nothing
// between the perf rows. Floats are printed exactly (%a).
struct Answers {
  std::vector<std::string> lines;
  void add(const char* what, GLenum e, const std::string& value) {
    char head[96];
    std::snprintf(head, sizeof head, "%s 0x%04x:", what, e);
    lines.push_back(head + value);
  }
};

std::string floats(const GLfloat* v, int n) {
  std::string out;
  for (int k = 0; k < n; ++k) {
    char b[48];
    std::snprintf(b, sizeof b, " %a", double(v[k]));
    out += b;
  }
  return out;
}

std::string doubles(const GLdouble* v, int n) {
  std::string out;
  for (int k = 0; k < n; ++k) {
    char b[48];
    std::snprintf(b, sizeof b, " %a", v[k]);
    out += b;
  }
  return out;
}

// A cap by every query that answers it.
void ask_cap(Answers& a, const char* what, GLenum cap) {
  GLboolean b = 7;
  GLint i = 7;
  GLfloat f = 7;
  GLdouble d = 7;
  GLboolean is = glIsEnabled(cap);
  glGetBooleanv(cap, &b);
  glGetIntegerv(cap, &i);
  glGetFloatv(cap, &f);
  glGetDoublev(cap, &d);
  a.add(what, cap,
        " is=" + std::to_string(is) + " b=" + std::to_string(b) + " i=" + std::to_string(i) +
            " f=" + floats(&f, 1) + " d=" + doubles(&d, 1));
}

void ask_current(Answers& a, const char* what, GLenum pname, int n) {
  GLfloat f[4] = {7, 7, 7, 7};
  GLdouble d[4] = {7, 7, 7, 7};
  glGetFloatv(pname, f);
  glGetDoublev(pname, d);
  a.add(what, pname, floats(f, n) + " /" + doubles(d, n));
}

void ask_matrix(Answers& a, const char* what, GLenum pname) {
  GLdouble d[16];
  for (GLdouble& x : d) x = 7;
  glGetDoublev(pname, d);
  a.add(what, pname, doubles(d, 16));
}

void ask_int(Answers& a, const char* what, GLenum pname, int n = 1) {
  GLint v[16];
  for (GLint& x : v) x = 7;
  glGetIntegerv(pname, v);
  std::string out;
  for (int k = 0; k < n; ++k) out += " " + std::to_string(v[k]);
  a.add(what, pname, out);
}

const GLenum kQueryCaps[] = {
    GL_ALPHA_TEST,
    GL_AUTO_NORMAL,
    GL_BLEND,
    GL_CLIP_PLANE0,
    GL_CLIP_PLANE2,
    GL_CLIP_PLANE5,
    GL_COLOR_LOGIC_OP,
    GL_COLOR_MATERIAL,
    GL_COLOR_SUM,
    GL_CULL_FACE,
    GL_DEPTH_TEST,
    GL_DITHER,
    GL_FOG,
    GL_INDEX_LOGIC_OP,
    GL_LIGHT0,
    GL_LIGHT1,
    GL_LIGHT3,
    GL_LIGHT7,
    GL_LIGHTING,
    GL_LINE_SMOOTH,
    GL_LINE_STIPPLE,
    GL_MAP1_COLOR_4,
    GL_MAP2_VERTEX_4,
    GL_MULTISAMPLE,
    GL_NORMALIZE,
    GL_POINT_SMOOTH,
    GL_POLYGON_OFFSET_FILL,
    GL_POLYGON_OFFSET_LINE,
    GL_POLYGON_OFFSET_POINT,
    GL_POLYGON_SMOOTH,
    GL_POLYGON_STIPPLE,
    GL_RESCALE_NORMAL,
    GL_SAMPLE_ALPHA_TO_COVERAGE,
    GL_SAMPLE_ALPHA_TO_ONE,
    GL_SAMPLE_COVERAGE,
    GL_SCISSOR_TEST,
    GL_STENCIL_TEST,
};
const GLenum kQueryUnitCaps[] = {GL_TEXTURE_1D,       GL_TEXTURE_2D,    GL_TEXTURE_3D,
                                 GL_TEXTURE_CUBE_MAP, GL_TEXTURE_GEN_S, GL_TEXTURE_GEN_T,
                                 GL_TEXTURE_GEN_R,    GL_TEXTURE_GEN_Q};
const GLenum kQueryClientCaps[] = {
    GL_VERTEX_ARRAY,    GL_NORMAL_ARRAY,    GL_COLOR_ARRAY,           GL_INDEX_ARRAY,
    GL_EDGE_FLAG_ARRAY, GL_FOG_COORD_ARRAY, GL_SECONDARY_COLOR_ARRAY, GL_TEXTURE_COORD_ARRAY};

void ask_all(Answers& a, const char* stage) {
  std::string s(stage);
  for (GLenum cap : kQueryCaps) ask_cap(a, (s + " cap").c_str(), cap);
  for (GLenum unit : {GL_TEXTURE0, GL_TEXTURE1}) {
    glActiveTexture(unit);
    std::string u = s + " unit" + std::to_string(unit - GL_TEXTURE0);
    for (GLenum cap : kQueryUnitCaps) ask_cap(a, (u + " cap").c_str(), cap);
    ask_current(a, (u + " texcoord").c_str(), GL_CURRENT_TEXTURE_COORDS, 4);
  }
  glActiveTexture(GL_TEXTURE0);
  ask_current(a, (s + " color").c_str(), GL_CURRENT_COLOR, 4);
  ask_current(a, (s + " normal").c_str(), GL_CURRENT_NORMAL, 3);
  ask_int(a, (s + " active texture").c_str(), GL_ACTIVE_TEXTURE);
  ask_int(a, (s + " list base").c_str(), GL_LIST_BASE);
}

void queries_scene(const GlWindow& w, const Options& o) {
  PFNGLCHROMIUMPARAMETERICRPROC dump = nullptr;
  if (o.perf_dump) dump = cr_function<PFNGLCHROMIUMPARAMETERICRPROC>("glChromiumParameteriCR");
  glViewport(0, 0, o.width, o.height);
  glClear(GL_COLOR_BUFFER_BIT);
  GLuint lists = glGenLists(9);
  GLuint texture = 0;
  glGenTextures(1, &texture);
  check_gl("creating the queries scene's lists");
  Answers a;
  if (dump) dump(GL_PERF_DUMP_COUNTERS_CR, 0);

  // Server-side enables, per-unit ones on two units.
  ask_all(a, "initial");
  for (GLenum cap :
       {GL_DEPTH_TEST, GL_LIGHTING, GL_LIGHT1, GL_CULL_FACE, GL_CLIP_PLANE2, GL_POLYGON_OFFSET_LINE,
        GL_NORMALIZE, GL_COLOR_MATERIAL, GL_FOG, GL_COLOR_SUM, GL_MAP1_COLOR_4})
    glEnable(cap);
  glDisable(GL_DITHER);
  glDisable(GL_MULTISAMPLE);
  glEnable(GL_TEXTURE_1D);
  glEnable(GL_TEXTURE_GEN_S);
  glActiveTexture(GL_TEXTURE1);
  glEnable(GL_TEXTURE_2D);
  glEnable(GL_TEXTURE_GEN_T);
  glBindTexture(GL_TEXTURE_2D, texture);
  glActiveTexture(GL_TEXTURE0);
  // Current values, of every decoded kind.
  glColor4f(0.25f, 0.5f, 0.75f, 0.125f);
  glNormal3f(0.1f, 0.2f, 0.3f);
  glTexCoord2f(0.5f, 0.25f);
  glMultiTexCoord3d(GL_TEXTURE1, 1.5, 2.5, 3.5);
  ask_all(a, "set");

  // The attribute stack: nested, and groups other than GL_ENABLE_BIT.
  glPushAttrib(GL_ENABLE_BIT);
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glPushAttrib(GL_COLOR_BUFFER_BIT);
  glEnable(GL_ALPHA_TEST);
  glDisable(GL_BLEND);
  glPopAttrib();
  ask_cap(a, "after inner pop cap", GL_BLEND);
  ask_cap(a, "after inner pop cap", GL_ALPHA_TEST);
  glPopAttrib();
  glPushAttrib(GL_LIGHTING_BIT | GL_CURRENT_BIT);
  glDisable(GL_LIGHT1);
  glEnable(GL_LIGHT3);
  glColor3ub(51, 102, 204);
  glTexCoord4i(1, 2, 3, 4);
  ask_current(a, "pushed color", GL_CURRENT_COLOR, 4);
  glPopAttrib();
  glPushAttrib(GL_TEXTURE_BIT);
  glActiveTexture(GL_TEXTURE1);
  glDisable(GL_TEXTURE_2D);
  glPopAttrib();
  ask_all(a, "popped");

  // Display lists: compiled (nothing changes until called), nested, with their own
  // attribute pushes and texture units; compile-and-execute; glCallLists through glListBase.
  glNewList(lists, GL_COMPILE);
  glEnable(GL_STENCIL_TEST);
  glColor3ub(51, 102, 204);
  glNormal3d(0.0, 1.0, 0.0);
  glBegin(GL_TRIANGLES);
  glVertex2f(-0.5f, -0.5f);
  glVertex2f(0.5f, -0.5f);
  glVertex2f(0.0f, 0.5f);
  glEnd();
  glEndList();
  glNewList(lists + 1, GL_COMPILE);
  glCallList(lists);
  glDisable(GL_CULL_FACE);
  glPushAttrib(GL_ENABLE_BIT);
  glEnable(GL_SCISSOR_TEST);
  glPopAttrib();
  glActiveTexture(GL_TEXTURE1);
  glMultiTexCoord2f(GL_TEXTURE1, 0.125f, 0.375f);
  glEnable(GL_TEXTURE_3D);
  glActiveTexture(GL_TEXTURE0);
  glEndList();
  ask_all(a, "compiled");
  glCallList(lists + 1);
  ask_all(a, "called");
  glNewList(lists + 2, GL_COMPILE_AND_EXECUTE);
  glEnable(GL_LINE_STIPPLE);
  glTexCoord1s(7);
  glEndList();
  glNewList(lists + 3, GL_COMPILE);
  glDisable(GL_STENCIL_TEST);
  glEndList();
  glNewList(lists + 4, GL_COMPILE);
  glColor4d(0.125, 0.25, 0.375, 0.5);
  glListBase(lists + 5);
  glEndList();
  static const GLubyte kOffsets[2] = {0, 1};
  glListBase(lists + 3);
  glCallLists(2, GL_UNSIGNED_BYTE, kOffsets);
  ask_all(a, "call lists");
  glListBase(0);
  // glCallLists compiled into a list runs the lists of the base in force when that list is
  // called, and what they do to the matrices and enables follows.
  glNewList(lists + 5, GL_COMPILE);
  glTranslatef(0.25f, 0.5f, 0.0f);
  glEnable(GL_POLYGON_STIPPLE);
  glEndList();
  glNewList(lists + 6, GL_COMPILE);
  glMatrixMode(GL_PROJECTION);
  glTranslatef(-0.5f, 0.0f, 0.0f);
  glMatrixMode(GL_MODELVIEW);
  glDisable(GL_FOG);
  glEndList();
  glNewList(lists + 7, GL_COMPILE);
  glCallLists(2, GL_UNSIGNED_BYTE, kOffsets);
  glEndList();
  glListBase(lists + 5);
  glCallList(lists + 7);
  glListBase(0);
  ask_matrix(a, "nested call lists", GL_MODELVIEW_MATRIX);
  ask_matrix(a, "nested call lists", GL_PROJECTION_MATRIX);
  ask_int(a, "nested call lists", GL_MATRIX_MODE);
  ask_cap(a, "nested call lists", GL_POLYGON_STIPPLE);
  ask_cap(a, "nested call lists", GL_FOG);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();

  // Client state (answered from the program's side in every case) and pixel store.
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glClientActiveTexture(GL_TEXTURE1);
  glEnableClientState(GL_TEXTURE_COORD_ARRAY);
  glClientActiveTexture(GL_TEXTURE0);
  glPushClientAttrib(GL_CLIENT_VERTEX_ARRAY_BIT);
  glDisableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glPopClientAttrib();
  glPixelStorei(GL_UNPACK_ALIGNMENT, 2);
  glPixelStorei(GL_PACK_ROW_LENGTH, 17);
  for (GLenum unit : {GL_TEXTURE0, GL_TEXTURE1}) {
    glClientActiveTexture(unit);
    std::string u = "client unit" + std::to_string(unit - GL_TEXTURE0) + " cap";
    for (GLenum cap : kQueryClientCaps) ask_cap(a, u.c_str(), cap);
    ask_int(a, "client active texture", GL_CLIENT_ACTIVE_TEXTURE);
  }
  glClientActiveTexture(GL_TEXTURE0);
  ask_int(a, "pixel store", GL_UNPACK_ALIGNMENT);
  ask_int(a, "pixel store", GL_PACK_ROW_LENGTH);
  glDisableClientState(GL_VERTEX_ARRAY);
  glDisableClientState(GL_COLOR_ARRAY);
  glClientActiveTexture(GL_TEXTURE1);
  glDisableClientState(GL_TEXTURE_COORD_ARRAY);
  glClientActiveTexture(GL_TEXTURE0);
  // What was already answered on the program's side.
  glScissor(3, 4, 50, 60);
  ask_int(a, "viewport", GL_VIEWPORT, 4);
  ask_int(a, "scissor", GL_SCISSOR_BOX, 4);
  glMatrixMode(GL_PROJECTION);
  ask_int(a, "matrix mode", GL_MATRIX_MODE);
  glMatrixMode(GL_MODELVIEW);
  glActiveTexture(GL_TEXTURE1);
  ask_int(a, "binding", GL_TEXTURE_BINDING_2D);
  glActiveTexture(GL_TEXTURE0);
  ask_int(a, "binding", GL_TEXTURE_BINDING_2D);
  if (dump) dump(GL_PERF_DUMP_COUNTERS_CR, 0);

  // What is not known on the program's side: a colour of a type not decoded there, integer
  // forms of current values, state that is not followed, lists through GL_FLOAT names.
  glColor4s(100, 200, 300, 32767);
  ask_current(a, "asked color", GL_CURRENT_COLOR, 4);
  ask_int(a, "asked color", GL_CURRENT_COLOR, 4);
  ask_int(a, "asked depth func", GL_DEPTH_FUNC);
  static const GLfloat kFloatNames[1] = {0.0f};
  glListBase(lists);
  glCallLists(1, GL_FLOAT, kFloatNames);
  glListBase(0);
  ask_cap(a, "asked cap", GL_STENCIL_TEST);
  ask_int(a, "asked list base", GL_LIST_BASE);
  // The same inside a list: what its lists did to the matrices is not known either.
  glNewList(lists + 8, GL_COMPILE);
  glCallLists(1, GL_FLOAT, kFloatNames);
  glEndList();
  glListBase(lists + 5);
  glCallList(lists + 8);
  glListBase(0);
  ask_matrix(a, "asked nested call lists", GL_MODELVIEW_MATRIX);
  ask_int(a, "asked nested call lists", GL_MATRIX_MODE);
  glLoadIdentity();
  if (dump) dump(GL_PERF_DUMP_COUNTERS_CR, 0);
  check_gl("the queries");

  for (const std::string& l : a.lines) std::printf("%s\n", l.c_str());
  std::printf("tessera-testdraw: queries scene, %zu answers\n", a.lines.size());
  std::fflush(stdout);
  glDisable(GL_SCISSOR_TEST);
  glClear(GL_COLOR_BUFFER_BIT);
  glXSwapBuffers(w.dpy, w.drawable);
  glDeleteLists(lists, 9);
  glDeleteTextures(1, &texture);
  check_gl("the end of the queries scene");
}

uint32_t fnv1a(const std::vector<uint8_t>& data) {
  uint32_t h = 2166136261u;
  for (uint8_t b : data) h = (h ^ b) * 16777619u;
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  Options o = parse_options(argc, argv);
  GlWindow w = open_window(o);
  if (o.perf) {
    perf_scene(w, o);
    close_window(w);
    return 0;
  }
  if (o.queries) {
    queries_scene(w, o);
    close_window(w);
    return 0;
  }
  // GL's initial raster position, kept for draw_pixels_and_bitmap.
  if (!o.basic) glPushAttrib(GL_CURRENT_BIT);
  Resources r = create_resources(o.basic, o.width, o.height);

  tessera::png::Image picture(o.width, o.height);
  for (int frame = 0; frame < o.frames; ++frame) {
    draw_frame(r, frame, o.width, o.height, o.basic);
    // Without --out nothing is read back: the picture is wherever the swap sends it.
    if (frame == o.frames - 1 && !o.out.empty()) {
      // Read before the swap: the back buffer is undefined afterwards.
      glReadBuffer(GL_BACK);
      glPixelStorei(GL_PACK_ALIGNMENT, 1);
      glReadPixels(0, 0, o.width, o.height, GL_RGBA, GL_UNSIGNED_BYTE, picture.rgba.data());
      check_gl("glReadPixels");
    }
    glXSwapBuffers(w.dpy, w.drawable);
  }
  picture.flip_vertical();
  // Alpha depends on the visual, so it is neither compared nor part of the checksum.
  for (size_t i = 3; i < picture.rgba.size(); i += 4) picture.rgba[i] = 255;

  std::string error;
  if (!o.out.empty() &&
      !tessera::png::write(o.out, picture, tessera::png::Channels::kRgb, &error)) {
    fail("cannot write " + error);
  }
  std::printf("tessera-testdraw: %dx%d frames=%d mode=%s crc=%08x out=%s\n", o.width, o.height,
              o.frames, o.fbconfig ? "fbconfig" : "visual", fnv1a(picture.rgba),
              o.out.empty() ? "-" : o.out.c_str());
  std::fflush(stdout);

  if (r.texture) glDeleteTextures(1, &r.texture);
  glDeleteLists(r.lists, 7);
  check_gl("cleanup");
  close_window(w);
  return 0;
}
