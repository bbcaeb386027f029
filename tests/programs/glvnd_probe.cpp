// tessera-glvnd-probe: a GL program of the kind LD_PRELOAD may not reach (integration.glvnd).
//
//   tessera-glvnd-probe [--dlopen LIBGL] --out FILE.png
//
// Linked only to glvnd's libOpenGL and libGLX (no libGL.so.1), it draws a still scene into a
// 160x120 window through GLX 1.3 (glXChooseFBConfig, glXCreateContextAttribsARB for a GL 2.1
// context, glXMakeContextCurrent), reads it back before the swap and writes it as PNG. With
// --dlopen it takes every GL and GLX function from dlopen(LIBGL) by that full path instead, as
// programs that load their GL at run time do: a preloaded faker does not see those calls, a
// glvnd vendor library does. Exit status 0 on success, 1 on a GL or X failure (named).

#include <GL/gl.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>

#include "png_io.h"

namespace {

[[noreturn]] void fail(const std::string& why) {
  std::fprintf(stderr, "tessera-glvnd-probe: %s\n", why.c_str());
  std::exit(1);
}

// The functions used, from the link or from dlopen.
struct Gl {
  decltype(&glXChooseFBConfig) ChooseFBConfig;
  decltype(&glXGetVisualFromFBConfig) GetVisualFromFBConfig;
  decltype(&glXGetProcAddressARB) GetProcAddressARB;
  decltype(&glXMakeContextCurrent) MakeContextCurrent;
  decltype(&glXSwapBuffers) SwapBuffers;
  decltype(&glXDestroyContext) DestroyContext;
  decltype(&glClearColor) ClearColor;
  decltype(&glClear) Clear;
  decltype(&glBegin) Begin;
  decltype(&glEnd) End;
  decltype(&glColor3f) Color3f;
  decltype(&glVertex2f) Vertex2f;
  decltype(&glReadPixels) ReadPixels;
  decltype(&glPixelStorei) PixelStorei;
  decltype(&glReadBuffer) ReadBuffer;
  decltype(&glGetError) GetError;
  decltype(&glGetString) GetString;
};

Gl linked() {
  return {&glXChooseFBConfig,
          &glXGetVisualFromFBConfig,
          &glXGetProcAddressARB,
          &glXMakeContextCurrent,
          &glXSwapBuffers,
          &glXDestroyContext,
          &glClearColor,
          &glClear,
          &glBegin,
          &glEnd,
          &glColor3f,
          &glVertex2f,
          &glReadPixels,
          &glPixelStorei,
          &glReadBuffer,
          &glGetError,
          &glGetString};
}

Gl opened(const char* path) {
  void* h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!h) fail(std::string("dlopen(") + path + "): " + dlerror());
  auto get = [h, path](auto& f, const char* name) {
    f = reinterpret_cast<std::remove_reference_t<decltype(f)>>(dlsym(h, name));
    if (!f) fail(std::string(path) + " has no " + name);
  };
  Gl g{};
  get(g.ChooseFBConfig, "glXChooseFBConfig");
  get(g.GetVisualFromFBConfig, "glXGetVisualFromFBConfig");
  get(g.GetProcAddressARB, "glXGetProcAddressARB");
  get(g.MakeContextCurrent, "glXMakeContextCurrent");
  get(g.SwapBuffers, "glXSwapBuffers");
  get(g.DestroyContext, "glXDestroyContext");
  get(g.ClearColor, "glClearColor");
  get(g.Clear, "glClear");
  get(g.Begin, "glBegin");
  get(g.End, "glEnd");
  get(g.Color3f, "glColor3f");
  get(g.Vertex2f, "glVertex2f");
  get(g.ReadPixels, "glReadPixels");
  get(g.PixelStorei, "glPixelStorei");
  get(g.ReadBuffer, "glReadBuffer");
  get(g.GetError, "glGetError");
  get(g.GetString, "glGetString");
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out, lib;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--dlopen" && i + 1 < argc) {
      lib = argv[++i];
    } else {
      fail("usage: tessera-glvnd-probe [--dlopen LIBGL] --out FILE.png");
    }
  }
  if (out.empty()) fail("--out FILE.png is missing");
  const Gl gl = lib.empty() ? linked() : opened(lib.c_str());
  constexpr int kW = 160, kH = 120;

  Display* dpy = XOpenDisplay(nullptr);
  if (!dpy) fail("cannot open the X display");
  const int attribs[] = {GLX_DRAWABLE_TYPE,
                         GLX_WINDOW_BIT,
                         GLX_RENDER_TYPE,
                         GLX_RGBA_BIT,
                         GLX_DOUBLEBUFFER,
                         True,
                         GLX_RED_SIZE,
                         8,
                         GLX_GREEN_SIZE,
                         8,
                         GLX_BLUE_SIZE,
                         8,
                         None};
  int n = 0;
  GLXFBConfig* configs = gl.ChooseFBConfig(dpy, DefaultScreen(dpy), attribs, &n);
  if (!configs || n < 1) fail("glXChooseFBConfig found no double-buffered RGB config");
  GLXFBConfig config = configs[0];
  XFree(configs);
  XVisualInfo* vi = gl.GetVisualFromFBConfig(dpy, config);
  if (!vi) fail("glXGetVisualFromFBConfig gave no visual");
  XSetWindowAttributes swa{};
  swa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
  Window win = XCreateWindow(dpy, RootWindow(dpy, vi->screen), 0, 0, kW, kH, 0, vi->depth,
                             InputOutput, vi->visual, CWColormap, &swa);
  XStoreName(dpy, win, "tessera-glvnd-probe");
  XMapWindow(dpy, win);
  XSync(dpy, False);
  XFree(vi);

  using CreateAttribs = GLXContext (*)(Display*, GLXFBConfig, GLXContext, Bool, const int*);
  auto create = reinterpret_cast<CreateAttribs>(
      gl.GetProcAddressARB(reinterpret_cast<const GLubyte*>("glXCreateContextAttribsARB")));
  if (!create) fail("no glXCreateContextAttribsARB");
  const int ctx_attribs[] = {GLX_CONTEXT_MAJOR_VERSION_ARB, 2, GLX_CONTEXT_MINOR_VERSION_ARB, 1,
                             None};
  GLXContext ctx = create(dpy, config, nullptr, True, ctx_attribs);
  if (!ctx) fail("glXCreateContextAttribsARB made no GL 2.1 context");
  if (!gl.MakeContextCurrent(dpy, win, win, ctx)) fail("glXMakeContextCurrent failed");
  std::printf("tessera-glvnd-probe: GL_RENDERER %s\n",
              reinterpret_cast<const char*>(gl.GetString(GL_RENDERER)));

  gl.ClearColor(0.1f, 0.2f, 0.6f, 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT);
  gl.Begin(GL_TRIANGLES);
  gl.Color3f(1, 0.5f, 0);
  gl.Vertex2f(-0.8f, -0.8f);
  gl.Color3f(0, 1, 0.25f);
  gl.Vertex2f(0.8f, -0.6f);
  gl.Color3f(1, 1, 1);
  gl.Vertex2f(0, 0.8f);
  gl.End();
  tessera::png::Image picture(kW, kH);
  gl.ReadBuffer(GL_BACK);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, kW, kH, GL_RGBA, GL_UNSIGNED_BYTE, picture.rgba.data());
  if (GLenum e = gl.GetError()) fail("GL error 0x" + std::to_string(e) + " after drawing");
  gl.SwapBuffers(dpy, win);
  picture.flip_vertical();
  for (std::size_t i = 3; i < picture.rgba.size(); i += 4) picture.rgba[i] = 255;
  std::string error;
  if (!tessera::png::write(out, picture, tessera::png::Channels::kRgb, &error))
    fail("cannot write " + error);
  gl.MakeContextCurrent(dpy, None, None, nullptr);
  gl.DestroyContext(dpy, ctx);
  XDestroyWindow(dpy, win);
  XCloseDisplay(dpy);
  return 0;
}
