// tessera-wallscene: a deterministic GL program for the wall tests. It draws what
// tessera-testdraw does not: a 3D texture, a GLSL program, a buffer-object draw and nested
// display lists, placed either across the whole window (--place spread) or all inside its
// lower-left quarter (--place corner), so that a wall can be checked both for the picture and
// for which servers received what.
//
//   tessera-wallscene [--place spread|corner] [--frames N] [--out FILE.png] [--bbox-hint]
//
// --bbox-hint tells tilesort the GLSL draw's bounds with glChromiumParametervCR
// (GL_OBJECT_BBOX_CR), as a program written for Chromium would; without it a shader draw
// has bounds nobody can know and goes to every tile.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/glx.h>
#include <GL/tessera_cr.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "png_io.h"

namespace {

constexpr int kSize = 256;

[[noreturn]] void fail(const std::string& why) {
  std::fprintf(stderr, "tessera-wallscene: %s\n", why.c_str());
  std::exit(1);
}

struct Options {
  bool corner = false;
  bool bbox_hint = false;
  int frames = 1;
  std::string out;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " wants a value");
      return argv[++i];
    };
    if (a == "--place") {
      std::string v = value();
      if (v != "spread" && v != "corner") fail("--place wants spread or corner, got '" + v + "'");
      o.corner = v == "corner";
    } else if (a == "--frames") {
      o.frames = std::atoi(value().c_str());
      if (o.frames < 1) fail("--frames wants a positive number");
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--bbox-hint") {
      o.bbox_hint = true;
    } else {
      fail("unknown argument '" + a +
           "' (usage: tessera-wallscene [--place spread|corner] [--frames N] [--out FILE.png] "
           "[--bbox-hint])");
    }
  }
  return o;
}

void check_gl(const char* where) {
  GLenum e = glGetError();
  if (e != GL_NO_ERROR) fail(std::string("GL error 0x") + std::to_string(e) + " after " + where);
}

// Where object i of 5 goes: a cell of a 3x2 grid over the window, or of the lower-left
// quarter. Returns x0, y0, x1, y1 in normalized device coordinates.
void cell(const Options& o, int i, float r[4]) {
  float x0 = -1, y0 = -1, w = 2, h = 2;
  if (o.corner) {
    w = 0.9f;  // stays clear of the quarter's edges, and of the tiles beyond them
    h = 0.9f;
  }
  float cw = w / 3, ch = h / 2;
  int cx = i % 3, cy = i / 3;
  r[0] = x0 + cx * cw + cw * 0.1f;
  r[1] = y0 + cy * ch + ch * 0.1f;
  r[2] = x0 + (cx + 1) * cw - cw * 0.1f;
  r[3] = y0 + (cy + 1) * ch - ch * 0.1f;
}

GLuint make_texture_3d() {
  const int n = 16;
  std::vector<unsigned char> texels(n * n * n * 4);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        unsigned char* t = &texels[std::size_t(((z * n + y) * n + x) * 4)];
        t[0] = static_cast<unsigned char>(x * 16);
        t[1] = static_cast<unsigned char>(y * 16);
        t[2] = static_cast<unsigned char>(z * 16);
        t[3] = 255;
      }
  GLuint tex;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_3D, tex);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_RGBA8, n, n, n, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels.data());
  glBindTexture(GL_TEXTURE_3D, 0);
  check_gl("the 3D texture");
  return tex;
}

GLuint make_texture_2d() {
  const int n = 8;
  std::vector<unsigned char> texels(n * n * 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      unsigned char* t = &texels[std::size_t((y * n + x) * 3)];
      bool on = (x + y) % 2 == 0;
      t[0] = on ? 240 : 20;
      t[1] = on ? 200 : 60;
      t[2] = on ? 40 : 180;
    }
  GLuint tex;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D, tex);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, n, n, 0, GL_RGB, GL_UNSIGNED_BYTE, texels.data());
  glBindTexture(GL_TEXTURE_2D, 0);
  check_gl("the 2D texture");
  return tex;
}

GLuint compile(GLenum kind, const char* source) {
  GLuint s = glCreateShader(kind);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    fail(std::string("shader did not compile: ") + log);
  }
  return s;
}

const char* const kVertexShader =
    "#version 110\n"
    "varying vec2 pos;\n"
    "void main() { pos = gl_Vertex.xy; gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex; "
    "}\n";
const char* const kFragmentShader =
    "#version 110\n"
    "uniform vec3 tint;\n"
    "varying vec2 pos;\n"
    // Stripes in window coordinates too: on a wall gl_FragCoord must still be the program's.
    "void main() {\n"
    "  float stripe = 0.75 + 0.25 * step(0.5, fract((gl_FragCoord.x + gl_FragCoord.y) / 20.0));\n"
    "  gl_FragColor = vec4(tint * (0.5 + 0.5 * fract(pos.x * 4.0)) * stripe, 1.0);\n"
    "}\n";

GLuint make_program() {
  GLuint p = glCreateProgram();
  glAttachShader(p, compile(GL_VERTEX_SHADER, kVertexShader));
  glAttachShader(p, compile(GL_FRAGMENT_SHADER, kFragmentShader));
  glLinkProgram(p);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) fail("the GLSL program did not link");
  check_gl("the GLSL program");
  return p;
}

// The same program through the ARB_shader_objects entry points.
template <class F>
F gl_function(const char* name) {
  auto f = reinterpret_cast<F>(glXGetProcAddressARB(reinterpret_cast<const GLubyte*>(name)));
  if (!f) fail(std::string(name) + " is not there");
  return f;
}

GLuint make_program_arb() {
  auto create_shader = gl_function<PFNGLCREATESHADEROBJECTARBPROC>("glCreateShaderObjectARB");
  auto source = gl_function<PFNGLSHADERSOURCEARBPROC>("glShaderSourceARB");
  auto compile_shader = gl_function<PFNGLCOMPILESHADERARBPROC>("glCompileShaderARB");
  auto create_program = gl_function<PFNGLCREATEPROGRAMOBJECTARBPROC>("glCreateProgramObjectARB");
  auto attach = gl_function<PFNGLATTACHOBJECTARBPROC>("glAttachObjectARB");
  auto link = gl_function<PFNGLLINKPROGRAMARBPROC>("glLinkProgramARB");
  auto parameter = gl_function<PFNGLGETOBJECTPARAMETERIVARBPROC>("glGetObjectParameterivARB");
  GLhandleARB p = create_program();
  for (auto [kind, text] : {std::pair{GL_VERTEX_SHADER_ARB, kVertexShader},
                            std::pair{GL_FRAGMENT_SHADER_ARB, kFragmentShader}}) {
    GLhandleARB sh = create_shader(kind);
    source(sh, 1, &text, nullptr);
    compile_shader(sh);
    GLint length = 0;
    parameter(sh, GL_OBJECT_SHADER_SOURCE_LENGTH_ARB, &length);
    // The program sees its own source, not the wall's rewrite of it.
    if (length != GLint(std::strlen(text)) + 1) fail("glGetObjectParameterivARB: source length");
    attach(p, sh);
  }
  link(p);
  GLint ok = 0;
  parameter(p, GL_OBJECT_LINK_STATUS_ARB, &ok);
  if (!ok) fail("the ARB_shader_objects program did not link");
  check_gl("the ARB_shader_objects program");
  return GLuint(p);
}

struct Scene {
  GLuint tex3d, tex2d, program, arb_program, vbo, lists;
};

Scene build(const Options& o) {
  Scene s;
  s.tex3d = make_texture_3d();
  s.tex2d = make_texture_2d();
  s.program = make_program();
  s.arb_program = make_program_arb();
  // A quad in a buffer object.
  float r[4];
  cell(o, 3, r);
  const float quad[] = {r[0], r[1], r[2], r[1], r[2], r[3], r[0], r[3]};
  glGenBuffers(1, &s.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, s.vbo);
  glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  // Nested lists: list+1 draws a fan and calls list+0, which draws a triangle.
  cell(o, 4, r);
  s.lists = glGenLists(3);
  glNewList(s.lists, GL_COMPILE);
  glColor3f(0.2f, 0.9f, 0.3f);
  glBegin(GL_TRIANGLES);
  glVertex2f(r[0], r[1]);
  glVertex2f((r[0] + r[2]) / 2, r[1]);
  glVertex2f(r[0], (r[1] + r[3]) / 2);
  glEnd();
  glEndList();
  glNewList(s.lists + 1, GL_COMPILE);
  glColor3f(0.9f, 0.4f, 0.7f);
  glBegin(GL_TRIANGLE_FAN);
  glVertex2f(r[2], r[3]);
  glVertex2f((r[0] + r[2]) / 2, r[3]);
  glVertex2f(r[2], (r[1] + r[3]) / 2);
  glVertex2f((r[0] + r[2]) / 2, (r[1] + r[3]) / 2);
  glEnd();
  glCallList(s.lists);
  glEndList();
  // The ARB program in use from inside a list: the lower half of the GLSL cell.
  cell(o, 2, r);
  glNewList(s.lists + 2, GL_COMPILE);
  glUseProgram(s.arb_program);
  glUniform3f(glGetUniformLocation(s.arb_program, "tint"), 1.0f, 0.5f, 0.2f);
  glRectf(r[0], r[1], r[2], (r[1] + r[3]) / 2);
  glUseProgram(0);
  glEndList();
  check_gl("the lists and buffer");
  return s;
}

void draw(const Options& o, const Scene& s, int frame) {
  glViewport(0, 0, kSize, kSize);
  glClearColor(0.1f, 0.1f, 0.15f, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(-1, 1, -1, 1, -1, 1);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  float r[4];

  // 0: a slice of the 3D texture, which one depends on the frame.
  cell(o, 0, r);
  glEnable(GL_TEXTURE_3D);
  glBindTexture(GL_TEXTURE_3D, s.tex3d);
  float depth = 0.25f + 0.125f * float(frame % 4);
  glColor3f(1, 1, 1);
  glBegin(GL_QUADS);
  glTexCoord3f(0, 0, depth);
  glVertex2f(r[0], r[1]);
  glTexCoord3f(1, 0, depth);
  glVertex2f(r[2], r[1]);
  glTexCoord3f(1, 1, depth);
  glVertex2f(r[2], r[3]);
  glTexCoord3f(0, 1, depth);
  glVertex2f(r[0], r[3]);
  glEnd();
  glDisable(GL_TEXTURE_3D);

  // 1: the 2D texture.
  cell(o, 1, r);
  glEnable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, s.tex2d);
  glBegin(GL_QUADS);
  glTexCoord2f(0, 0);
  glVertex2f(r[0], r[1]);
  glTexCoord2f(1, 0);
  glVertex2f(r[2], r[1]);
  glTexCoord2f(1, 1);
  glVertex2f(r[2], r[3]);
  glTexCoord2f(0, 1);
  glVertex2f(r[0], r[3]);
  glEnd();
  glDisable(GL_TEXTURE_2D);

  // 2: the GLSL program.
  cell(o, 2, r);
  PFNGLCHROMIUMPARAMETERVCRPROC bbox = nullptr;
  if (o.bbox_hint) {
    bbox = reinterpret_cast<PFNGLCHROMIUMPARAMETERVCRPROC>(
        glXGetProcAddressARB(reinterpret_cast<const GLubyte*>("glChromiumParametervCR")));
    if (!bbox) fail("--bbox-hint: glChromiumParametervCR is not there");
    const GLfloat box[6] = {r[0], r[1], 0, r[2], r[3], 0};
    bbox(GL_OBJECT_BBOX_CR, GL_FLOAT, 6, box);
  }
  glUseProgram(s.program);
  glUniform3f(glGetUniformLocation(s.program, "tint"), 0.3f, 0.6f, 1.0f);
  glRectf(r[0], (r[1] + r[3]) / 2, r[2], r[3]);
  glUseProgram(0);
  glCallList(s.lists + 2);
  if (bbox) bbox(GL_DEFAULT_BBOX_CR, GL_FLOAT, 0, nullptr);

  // 3: the buffer object.
  glColor3f(0.95f, 0.6f, 0.1f);
  glBindBuffer(GL_ARRAY_BUFFER, s.vbo);
  glEnableClientState(GL_VERTEX_ARRAY);
  glVertexPointer(2, GL_FLOAT, 0, nullptr);
  glDrawArrays(GL_QUADS, 0, 4);
  glDisableClientState(GL_VERTEX_ARRAY);
  glBindBuffer(GL_ARRAY_BUFFER, 0);

  // 4: the nested lists.
  glCallList(s.lists + 1);
  check_gl("drawing");
}

}  // namespace

int main(int argc, char** argv) {
  Options o = parse(argc, argv);
  Display* dpy = XOpenDisplay(nullptr);
  if (!dpy) fail("cannot open the X display");
  int attribs[] = {GLX_RGBA, GLX_DOUBLEBUFFER, GLX_RED_SIZE, 8,   GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE,
                   8,        GLX_DEPTH_SIZE,   16,           None};
  XVisualInfo* vi = glXChooseVisual(dpy, DefaultScreen(dpy), attribs);
  if (!vi) fail("no double-buffered RGB visual");
  GLXContext ctx = glXCreateContext(dpy, vi, nullptr, True);
  if (!ctx) fail("glXCreateContext failed");
  XSetWindowAttributes wa;
  std::memset(&wa, 0, sizeof wa);
  wa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
  wa.event_mask = StructureNotifyMask;
  ::Window win = XCreateWindow(dpy, RootWindow(dpy, vi->screen), 0, 0, kSize, kSize, 0, vi->depth,
                               InputOutput, vi->visual, CWColormap | CWEventMask, &wa);
  XMapWindow(dpy, win);
  for (XEvent ev;;) {
    XNextEvent(dpy, &ev);
    if (ev.type == MapNotify) break;
  }
  if (!glXMakeCurrent(dpy, win, ctx)) fail("glXMakeCurrent failed");
  Scene s = build(o);
  for (int f = 0; f < o.frames; ++f) {
    draw(o, s, f);
    if (f + 1 == o.frames && !o.out.empty()) {
      tessera::png::Image img(kSize, kSize);
      glReadPixels(0, 0, kSize, kSize, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
      check_gl("glReadPixels");
      img.flip_vertical();
      std::string error;
      if (!tessera::png::write(o.out, img, tessera::png::Channels::kRgb, &error)) fail(error);
    }
    glXSwapBuffers(dpy, win);
  }
  glXMakeCurrent(dpy, None, nullptr);
  glXDestroyContext(dpy, ctx);
  XDestroyWindow(dpy, win);
  XFree(vi);
  XCloseDisplay(dpy);
  return 0;
}
