// tessera-memory-cap: a program that asks a server for more texture and buffer memory than
// its cap (crserver --client-memory-mb CAP), as a runaway or hostile client would, and checks
// that it gets GL's GL_OUT_OF_MEMORY and nothing worse:
//   1. 4 MiB textures (1024x1024 GL_RGBA8, no data) in new texture objects until one is
//      GL_OUT_OF_MEMORY: the count must be CAP / 4 give or take two (the window's own
//      textures and rounding);
//   2. after deleting them all, as many fit again (deleting gives the memory back);
//   3. a 1 GiB glBufferData is GL_OUT_OF_MEMORY, a 1 MiB one is not;
//   4. a glReadPixels whose output is larger than the cap is GL_OUT_OF_MEMORY;
//   5. GL still draws: a clear colour reads back, and the frames are swapped.
//
//   tessera-memory-cap --cap-mb CAP [--frames N]
//
// Exit status 0 only when all of it holds; each failure is named on stderr.

#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

int failures = 0;

[[noreturn]] void fatal(const std::string& why) {
  std::fprintf(stderr, "tessera-memory-cap: %s\n", why.c_str());
  std::exit(1);
}

void check(bool ok, const std::string& what) {
  if (ok) return;
  std::fprintf(stderr, "tessera-memory-cap: FAILED: %s\n", what.c_str());
  ++failures;
}

std::string hex(GLenum e) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04x", e);
  return b;
}

// Makes 4 MiB textures until one is refused; returns how many were made.
int fill_textures(std::vector<GLuint>& names, int most) {
  for (int i = 0; i < most; ++i) {
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 1024, 1024, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    GLenum e = glGetError();
    if (e == GL_OUT_OF_MEMORY) {
      glDeleteTextures(1, &t);
      return i;
    }
    if (e != GL_NO_ERROR) fatal("glTexImage2D raised " + hex(e) + ", not GL_OUT_OF_MEMORY");
    names.push_back(t);
  }
  return most;
}

}  // namespace

int main(int argc, char** argv) {
  int cap = 0, frames = 3;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--cap-mb" && i + 1 < argc) {
      cap = std::atoi(argv[++i]);
    } else if (a == "--frames" && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else {
      fatal("usage: tessera-memory-cap --cap-mb CAP [--frames N]");
    }
  }
  if (cap < 8) fatal("--cap-mb of at least 8 is needed");

  Display* dpy = XOpenDisplay(nullptr);
  if (!dpy) fatal("cannot open the X display");
  int attr[] = {GLX_RGBA, GLX_RED_SIZE,     8,   GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE,
                8,        GLX_DOUBLEBUFFER, None};
  XVisualInfo* vi = glXChooseVisual(dpy, DefaultScreen(dpy), attr);
  if (!vi) fatal("no double-buffered RGB visual");
  XSetWindowAttributes swa{};
  swa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
  Window win = XCreateWindow(dpy, RootWindow(dpy, vi->screen), 0, 0, 64, 64, 0, vi->depth,
                             InputOutput, vi->visual, CWColormap, &swa);
  XMapWindow(dpy, win);
  GLXContext ctx = glXCreateContext(dpy, vi, nullptr, True);
  if (!ctx || !glXMakeCurrent(dpy, win, ctx)) fatal("cannot make a GL context current");

  // 1. Up to the cap.
  const int expected = cap / 4;
  std::vector<GLuint> names;
  int made = fill_textures(names, expected + 8);
  std::printf("textures of 4 MiB before GL_OUT_OF_MEMORY: %d (cap %d MiB)\n", made, cap);
  check(made >= expected - 2 && made <= expected, "made " + std::to_string(made) +
                                                      " textures of 4 MiB under a cap of " +
                                                      std::to_string(cap) + " MiB");
  check(glGetError() == GL_NO_ERROR, "the error was reported once");

  // 2. Deleting gives it back.
  glDeleteTextures(static_cast<GLsizei>(names.size()), names.data());
  names.clear();
  int again = fill_textures(names, expected + 8);
  std::printf("after deleting them: %d\n", again);
  check(again == made,
        "after deleting, " + std::to_string(again) + " fit, not " + std::to_string(made));
  glDeleteTextures(static_cast<GLsizei>(names.size()), names.data());

  // 3. Buffers.
  auto gen_buffers = reinterpret_cast<PFNGLGENBUFFERSPROC>(
      glXGetProcAddressARB(reinterpret_cast<const GLubyte*>("glGenBuffers")));
  auto bind_buffer = reinterpret_cast<PFNGLBINDBUFFERPROC>(
      glXGetProcAddressARB(reinterpret_cast<const GLubyte*>("glBindBuffer")));
  auto buffer_data = reinterpret_cast<PFNGLBUFFERDATAPROC>(
      glXGetProcAddressARB(reinterpret_cast<const GLubyte*>("glBufferData")));
  auto delete_buffers = reinterpret_cast<PFNGLDELETEBUFFERSPROC>(
      glXGetProcAddressARB(reinterpret_cast<const GLubyte*>("glDeleteBuffers")));
  if (!gen_buffers || !bind_buffer || !buffer_data || !delete_buffers) fatal("no buffer objects");
  GLuint buf = 0;
  gen_buffers(1, &buf);
  bind_buffer(GL_ARRAY_BUFFER, buf);
  buffer_data(GL_ARRAY_BUFFER, GLsizeiptr(1) << 30, nullptr, GL_STATIC_DRAW);
  GLenum e = glGetError();
  check(e == GL_OUT_OF_MEMORY, "a 1 GiB glBufferData raised " + hex(e));
  buffer_data(GL_ARRAY_BUFFER, GLsizeiptr(1) << 20, nullptr, GL_STATIC_DRAW);
  e = glGetError();
  check(e == GL_NO_ERROR, "a 1 MiB glBufferData raised " + hex(e));
  bind_buffer(GL_ARRAY_BUFFER, 0);
  delete_buffers(1, &buf);

  // 4. An output larger than the cap (4 bytes x 4 channels a pixel).
  const GLsizei side = 1024;
  const int factor = cap / 16 + 1;  // side x side x 16 bytes = 16 MiB, times factor > cap
  std::vector<float> big(std::size_t(side) * side * 4 * factor, -1.0f);
  glReadPixels(0, 0, side, side * factor, GL_RGBA, GL_FLOAT, big.data());
  e = glGetError();
  check(e == GL_OUT_OF_MEMORY,
        "a glReadPixels of " + std::to_string(16 * factor) + " MiB raised " + hex(e));

  // 5. GL still draws.
  for (int f = 0; f < frames; ++f) {
    glClearColor(0.25f, 0.5f, 0.75f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    unsigned char px[4] = {0, 0, 0, 0};
    glReadPixels(8, 8, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, px);
    check(px[0] > 60 && px[0] < 68 && px[1] > 123 && px[1] < 132 && px[2] > 187 && px[2] < 196,
          "the clear colour reads back as " + std::to_string(px[0]) + "," + std::to_string(px[1]) +
              "," + std::to_string(px[2]));
    glXSwapBuffers(dpy, win);
  }
  e = glGetError();
  check(e == GL_NO_ERROR, "drawing raised " + hex(e));

  glXMakeCurrent(dpy, None, nullptr);
  glXDestroyContext(dpy, ctx);
  XDestroyWindow(dpy, win);
  XCloseDisplay(dpy);
  if (failures) std::fprintf(stderr, "tessera-memory-cap: %d checks failed\n", failures);
  return failures ? 1 : 0;
}
