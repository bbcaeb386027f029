// tessera-ranks: one rank of a parallel GL program, for the server's barriers, semaphores and
// combined swaps. Markers are glClearStencil(rank * 1000 + step) calls, harmless state that a
// server-side print SPU logs in the order the server executed them.
//
//   tessera-ranks --scenario barrier|semaphore|deadlock|compose [--rank R] [--ranks N]
//                 [--parts P] [--size S]
// Rank and ranks default to CR_RANK and CR_SIZE. Scenarios:
//   barrier    3 rounds of marker(10+k), glBarrierExecCR, marker(20+k); the last rank starts
//              late, so a barrier that did not hold would show in the order.
//   semaphore  3 ranks: ranks 1 and 2 park on semaphore 7 in that order (made certain with
//              semaphores 8 and 9), rank 0 then marks 50 and V's twice: ranks 1 and 2 mark 40
//              after it, rank 1 first.
//   deadlock   every rank executes barrier 3, made for one rank more than there are; then
//              exits.
//   compose    P overlapping blended quads (default 3) drawn in order, quad q by rank q % N,
//              each after a barrier; rank 0 clears first; every rank swaps once. With any N
//              the frame is the one a single rank draws.

#include <GL/gl.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "GL/tessera_cr.h"

namespace {

[[noreturn]] void fail(const std::string& why) {
  std::fprintf(stderr, "tessera-ranks: %s\n", why.c_str());
  std::exit(1);
}

struct Cr {
  void (*barrier_create)(GLuint, GLuint);
  void (*barrier_exec)(GLuint);
  void (*barrier_destroy)(GLuint);
  void (*semaphore_create)(GLuint, GLuint);
  void (*semaphore_p)(GLuint);
  void (*semaphore_v)(GLuint);
  void (*semaphore_destroy)(GLuint);
};

template <class F>
void load(F** out, const char* name) {
  *out = reinterpret_cast<F*>(glXGetProcAddress(reinterpret_cast<const GLubyte*>(name)));
  if (!*out) fail(std::string(name) + " is not there: run this under Tessera's faker");
}

Cr load_cr() {
  Cr c{};
  load(&c.barrier_create, "glBarrierCreateCR");
  load(&c.barrier_exec, "glBarrierExecCR");
  load(&c.barrier_destroy, "glBarrierDestroyCR");
  load(&c.semaphore_create, "glSemaphoreCreateCR");
  load(&c.semaphore_p, "glSemaphorePCR");
  load(&c.semaphore_v, "glSemaphoreVCR");
  load(&c.semaphore_destroy, "glSemaphoreDestroyCR");
  return c;
}

void marker(int rank, int step) {
  glClearStencil(rank * 1000 + step);
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

void barrier_rounds(const Cr& cr, int rank, int ranks) {
  cr.barrier_create(1, GLuint(ranks));
  for (int k = 0; k < 3; ++k) {
    if (k == 0 && rank == ranks - 1) usleep(300 * 1000);
    marker(rank, 10 + k);
    glFlush();
    cr.barrier_exec(1);
    marker(rank, 20 + k);
    glFlush();
  }
}

void semaphores(const Cr& cr, int rank, int ranks) {
  if (ranks != 3) fail("the semaphore scenario takes 3 ranks");
  for (GLuint s : {7u, 8u, 9u}) cr.semaphore_create(s, 0);
  glFlush();
  if (rank == 1) {
    marker(1, 30);
    cr.semaphore_v(8);  // rank 2 may P(7) only after this rank has
    cr.semaphore_p(7);
    marker(1, 40);
  } else if (rank == 2) {
    cr.semaphore_p(8);
    marker(2, 30);
    cr.semaphore_v(9);  // rank 0 may V(7) only after this rank waits on it
    cr.semaphore_p(7);
    marker(2, 40);
  } else {
    cr.semaphore_p(9);
    marker(0, 50);
    cr.semaphore_v(7);
    cr.semaphore_v(7);
  }
  glFlush();
}

void compose(const Cr& cr, int rank, int ranks, int parts, int size) {
  cr.barrier_create(2, GLuint(ranks));
  glViewport(0, 0, size, size);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0, 1, 0, 1, -1, 1);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  if (rank == 0) {
    glClearColor(0.1f, 0.1f, 0.2f, 1);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  for (int q = 0; q < parts; ++q) {
    cr.barrier_exec(2);  // quad q goes over quad q-1, whoever drew that
    if (q % ranks != rank) continue;
    float x = 0.1f + 0.2f * float(q), y = 0.15f + 0.15f * float(q);
    glColor4f(float(q % 3 == 0), float(q % 3 == 1), float(q % 3 == 2), 0.6f);
    glBegin(GL_QUADS);
    glVertex2f(x, y);
    glVertex2f(x + 0.4f, y);
    glVertex2f(x + 0.4f, y + 0.4f);
    glVertex2f(x, y + 0.4f);
    glEnd();
  }
  cr.barrier_exec(2);  // every quad is drawn before anyone swaps
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario;
  int rank = env_int("CR_RANK", 0), ranks = env_int("CR_SIZE", 1), parts = 3, size = 96;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (i + 1 >= argc) fail(a + " wants a value");
    std::string v = argv[++i];
    if (a == "--scenario") {
      scenario = v;
    } else if (a == "--rank") {
      rank = std::atoi(v.c_str());
    } else if (a == "--ranks") {
      ranks = std::atoi(v.c_str());
    } else if (a == "--parts") {
      parts = std::atoi(v.c_str());
    } else if (a == "--size") {
      size = std::atoi(v.c_str());
    } else {
      fail("unknown argument '" + a + "'");
    }
  }
  if (ranks < 1 || rank < 0 || rank >= ranks) fail("rank must be 0 to ranks-1");
  if (parts < 1 || size < 8) fail("--parts >= 1 and --size >= 8");

  Display* dpy = XOpenDisplay(nullptr);
  if (!dpy) fail("cannot open the X display");
  int attribs[] = {GLX_RGBA, GLX_DOUBLEBUFFER, GLX_RED_SIZE, 8, GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE, 8,
                   None};
  XVisualInfo* vi = glXChooseVisual(dpy, DefaultScreen(dpy), attribs);
  if (!vi) fail("no double-buffered RGB visual");
  GLXContext ctx = glXCreateContext(dpy, vi, nullptr, True);
  XSetWindowAttributes wa;
  std::memset(&wa, 0, sizeof wa);
  wa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
  ::Window win =
      XCreateWindow(dpy, RootWindow(dpy, vi->screen), 0, 0, unsigned(size), unsigned(size), 0,
                    vi->depth, InputOutput, vi->visual, CWColormap, &wa);
  XMapWindow(dpy, win);
  XSync(dpy, False);
  if (!ctx || !glXMakeCurrent(dpy, win, ctx)) fail("cannot make a context current");
  Cr cr = load_cr();

  if (scenario == "barrier") {
    barrier_rounds(cr, rank, ranks);
  } else if (scenario == "semaphore") {
    semaphores(cr, rank, ranks);
  } else if (scenario == "deadlock") {
    cr.barrier_create(3, GLuint(ranks + 1));
    cr.barrier_exec(3);
    glFlush();
  } else if (scenario == "compose") {
    compose(cr, rank, ranks, parts, size);
  } else {
    fail("--scenario barrier, semaphore, deadlock or compose");
  }
  // A deadlocked rank must not wait for the server: no swap, which is a round trip.
  if (scenario != "deadlock") glXSwapBuffers(dpy, win);
  std::printf("rank %d of %d: %s done\n", rank, ranks, scenario.c_str());
  glXMakeCurrent(dpy, None, nullptr);
  glXDestroyContext(dpy, ctx);
  XDestroyWindow(dpy, win);
  XFree(vi);
  XCloseDisplay(dpy);
  return 0;
}
