// tessera-threads: a GL program that draws from several threads at once, each with its own
// X connection, window and context, for the stream's per-thread buffers. Every thread draws
// its own deterministic picture for a number of frames, at the same time as the others, and
// writes what its glReadPixels returns.
//
//   tessera-threads [--threads N] [--frames N] [--out PREFIX]   (PREFIX-<thread>.png)

#include <GL/gl.h>
#include <GL/glx.h>
#include <X11/Xlib.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "png_io.h"

namespace {

constexpr int kSize = 128;

// GLX calls (set-up, swaps, tear-down) one thread at a time. Directly, on Debian 12's glvnd
// and Mesa, three threads swapping and destroying their contexts at once corrupt the heap in
// about 1 run of 14 (integration.threads' direct run aborted in glXDestroyContext with
// "malloc_consolidate(): unaligned fastbin chunk detected"; 0 of 80 with this lock). The GL
// drawing, which is what the threads test, stays concurrent.
std::mutex g_glx_setup;

[[noreturn]] void fail(const std::string& why) {
  std::fprintf(stderr, "tessera-threads: %s\n", why.c_str());
  std::exit(1);
}

// Thread `index`, frame `frame`: many small calls, so that the threads' buffers interleave
// on the wire long before a frame is done.
void draw(int index, int frame) {
  glViewport(0, 0, kSize, kSize);
  glClearColor(0.1f * float(index + 1), 0.05f, 0.2f, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0, kSize, 0, kSize, -1, 1);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glBegin(GL_TRIANGLES);
  for (int i = 0; i < 400; ++i) {
    float x = float((i * 37 + index * 11 + frame * 5) % (kSize - 8));
    float y = float((i * 53 + index * 29) % (kSize - 8));
    glColor3f(float(i % 7) / 6.0f, float((i + index) % 5) / 4.0f, float(index) / 3.0f);
    glVertex2f(x, y);
    glVertex2f(x + 8, y);
    glVertex2f(x + 4, y + 8);
  }
  glEnd();
}

void run(int index, int frames, const std::string& out, std::string* error) {
  std::unique_lock setup(g_glx_setup);
  Display* dpy = XOpenDisplay(nullptr);
  if (!dpy) {
    *error = "cannot open the X display";
    return;
  }
  int attribs[] = {GLX_RGBA, GLX_DOUBLEBUFFER, GLX_RED_SIZE, 8, GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE, 8,
                   None};
  XVisualInfo* vi = glXChooseVisual(dpy, DefaultScreen(dpy), attribs);
  if (!vi) {
    *error = "no double-buffered RGB visual";
    return;
  }
  GLXContext ctx = glXCreateContext(dpy, vi, nullptr, True);
  XSetWindowAttributes wa;
  std::memset(&wa, 0, sizeof wa);
  wa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
  wa.event_mask = StructureNotifyMask;
  ::Window win =
      XCreateWindow(dpy, RootWindow(dpy, vi->screen), index * (kSize + 10), 0, kSize, kSize, 0,
                    vi->depth, InputOutput, vi->visual, CWColormap | CWEventMask, &wa);
  XMapWindow(dpy, win);
  for (XEvent ev;;) {
    XNextEvent(dpy, &ev);
    if (ev.type == MapNotify) break;
  }
  if (!ctx || !glXMakeCurrent(dpy, win, ctx)) {
    *error = "cannot make a context current";
    return;
  }
  setup.unlock();
  for (int f = 0; f < frames; ++f) {
    draw(index, f);
    if (f + 1 == frames && !out.empty()) {
      tessera::png::Image img(kSize, kSize);
      glReadPixels(0, 0, kSize, kSize, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
      img.flip_vertical();
      std::string file = out + "-" + std::to_string(index) + ".png";
      if (!tessera::png::write(file, img, tessera::png::Channels::kRgb, error)) return;
    }
    {
      std::lock_guard swap(g_glx_setup);
      glXSwapBuffers(dpy, win);
    }
  }
  if (glGetError() != GL_NO_ERROR) *error = "a GL error";
  setup.lock();
  glXMakeCurrent(dpy, None, nullptr);
  glXDestroyContext(dpy, ctx);
  XDestroyWindow(dpy, win);
  XFree(vi);
  XCloseDisplay(dpy);
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, frames = 3;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (i + 1 >= argc) fail(a + " wants a value");
    if (a == "--threads") {
      threads = std::atoi(argv[++i]);
    } else if (a == "--frames") {
      frames = std::atoi(argv[++i]);
    } else if (a == "--out") {
      out = argv[++i];
    } else {
      fail("unknown argument '" + a +
           "' (usage: tessera-threads [--threads N] [--frames N] "
           "[--out PREFIX])");
    }
  }
  if (threads < 1 || threads > 8 || frames < 1) fail("--threads 1..8 and --frames >= 1");
  // Every thread has its own Display; Xlib still wants to know threads are about.
  if (!XInitThreads()) fail("XInitThreads failed");
  std::vector<std::string> errors(static_cast<std::size_t>(threads));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(run, t, frames, out, &errors[std::size_t(t)]);
  for (std::thread& t : pool) t.join();
  for (int t = 0; t < threads; ++t)
    if (!errors[std::size_t(t)].empty())
      fail("thread " + std::to_string(t) + ": " + errors[std::size_t(t)]);
  return 0;
}
