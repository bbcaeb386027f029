// tessera-volren: the parallel volume renderer of Bethel et al. (2003) on tessera_scenegraph.
// A synthetic turbulence field (640x256x256 by default) cut into 64^3 blocks owned round
// robin by the ranks; each rank makes 3D textures of its own blocks only, and all ranks
// draw the blocks in one global back-to-front order, ordered across ranks by barriers. The
// model turns 360 degrees about Y over the frames. See docs/scenegraph.md.
//
//   tessera-volren [--dims X,Y,Z] [--block N] [--frames N] [--size WxH] [--png FILE]
//                  [--lod] [--lod-factor F] [--seed N] [--rank R] [--ranks N]
//                  [--no-bbox] [--no-outline]
//
// stdout: one "start" line, one "frame" line per frame, one "end" line, key=value fields.

#include <GL/gl.h>
#include <GL/glx.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "png_io.h"
#include "tessera/scenegraph/node.h"
#include "tessera/scenegraph/octmesh.h"
#include "tessera/scenegraph/parallel.h"
#include "tessera/scenegraph/renderer.h"
#include "volume.h"

namespace sg = tessera::scenegraph;
namespace vr = tessera::volren;

namespace {

constexpr int kLodFactor = 4;

const char* kUsage =
    "usage: tessera-volren [--dims X,Y,Z] [--block N] [--frames N] [--size WxH] [--png FILE]\n"
    "                      [--lod] [--lod-factor F] [--seed N] [--rank R] [--ranks N]\n"
    "                      [--no-bbox] [--no-outline]";

struct Options {
  vr::Dims dims{640, 256, 256};
  int block = 64;
  int frames = 18;
  int width = 512, height = 512;
  std::string png;
  bool lod = false;
  double lod_factor = 1.0;
  std::uint32_t seed = 2003;
  std::optional<int> rank, ranks;
  bool bbox = true;
  bool outline = true;
};

long parse_long(const std::string& flag, const std::string& v, long lo, long hi) {
  char* end = nullptr;
  errno = 0;
  long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno == ERANGE || n < lo || n > hi)
    throw std::runtime_error(flag + " '" + v + "': wants a whole number from " +
                             std::to_string(lo) + " to " + std::to_string(hi));
  return n;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " wants a value\n" + kUsage);
      return argv[++i];
    };
    if (a == "--dims") {
      o.dims = vr::parse_dims(value());
    } else if (a == "--block") {
      o.block = int(parse_long(a, value(), 1, 4096));
    } else if (a == "--frames") {
      o.frames = int(parse_long(a, value(), 1, 1000000));
    } else if (a == "--size") {
      std::string v = value();
      std::size_t x = v.find('x');
      if (x == std::string::npos) throw std::runtime_error("--size '" + v + "': wants WxH");
      o.width = int(parse_long("--size width", v.substr(0, x), 1, 16384));
      o.height = int(parse_long("--size height", v.substr(x + 1), 1, 16384));
    } else if (a == "--png") {
      o.png = value();
    } else if (a == "--lod") {
      o.lod = true;
    } else if (a == "--lod-factor") {
      std::string v = value();
      char* end = nullptr;
      o.lod_factor = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(o.lod_factor > 0) || !std::isfinite(o.lod_factor))
        throw std::runtime_error("--lod-factor '" + v + "': wants a number above 0");
    } else if (a == "--seed") {
      o.seed = std::uint32_t(parse_long(a, value(), 0, 4294967295L));
    } else if (a == "--rank") {
      o.rank = int(parse_long(a, value(), 0, 1000000));
    } else if (a == "--ranks") {
      o.ranks = int(parse_long(a, value(), 1, 1000000));
    } else if (a == "--no-bbox") {
      o.bbox = false;
    } else if (a == "--no-outline") {
      o.outline = false;
    } else if (a == "--help" || a == "-h") {
      std::puts(kUsage);
      std::exit(0);
    } else {
      throw std::runtime_error("unknown argument '" + a + "'\n" + kUsage);
    }
  }
  if (o.lod && o.block % kLodFactor != 0)
    throw std::runtime_error("--lod: the block size " + std::to_string(o.block) +
                             " must be a multiple of " + std::to_string(kLodFactor));
  return o;
}

struct Window {
  Display* dpy = nullptr;
  XVisualInfo* vi = nullptr;
  GLXContext ctx = nullptr;
  ::Window win = 0;

  Window(int width, int height) {
    dpy = XOpenDisplay(nullptr);
    if (!dpy) throw std::runtime_error("cannot open the X display (is DISPLAY set?)");
    int attribs[] = {
        GLX_RGBA, GLX_DOUBLEBUFFER, GLX_RED_SIZE, 8,   GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE,
        8,        GLX_DEPTH_SIZE,   16,           None};
    vi = glXChooseVisual(dpy, DefaultScreen(dpy), attribs);
    if (!vi) throw std::runtime_error("no double-buffered RGB visual with depth");
    ctx = glXCreateContext(dpy, vi, nullptr, True);
    if (!ctx) throw std::runtime_error("glXCreateContext failed");
    XSetWindowAttributes wa;
    std::memset(&wa, 0, sizeof wa);
    wa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
    wa.event_mask = StructureNotifyMask;
    win = XCreateWindow(dpy, RootWindow(dpy, vi->screen), 0, 0, unsigned(width), unsigned(height),
                        0, vi->depth, InputOutput, vi->visual, CWColormap | CWEventMask, &wa);
    XStoreName(dpy, win, "tessera-volren");
    XMapWindow(dpy, win);
    for (XEvent ev;;) {
      XNextEvent(dpy, &ev);
      if (ev.type == MapNotify) break;
    }
    if (!glXMakeCurrent(dpy, win, ctx)) throw std::runtime_error("glXMakeCurrent failed");
  }
  ~Window() {
    glXMakeCurrent(dpy, None, nullptr);
    if (ctx) glXDestroyContext(dpy, ctx);
    if (win) XDestroyWindow(dpy, win);
    if (vi) XFree(vi);
    XCloseDisplay(dpy);
  }
};

// What a rank keeps of one of its blocks.
struct OwnedBlock {
  std::unique_ptr<sg::Octmesh> full;
  std::unique_ptr<sg::Octmesh> reduced;  // with --lod
};

struct Counters {
  int full = 0, reduced = 0;
};

void draw_outline(const vr::Dims& d) {
  const double x = d[0], y = d[1], z = d[2];
  const double c[8][3] = {{0, 0, 0}, {x, 0, 0}, {x, y, 0}, {0, y, 0},
                          {0, 0, z}, {x, 0, z}, {x, y, z}, {0, y, z}};
  const int e[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                        {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  glColor3f(0.55f, 0.55f, 0.6f);
  glBegin(GL_LINES);
  for (const auto& edge : e)
    for (int k : edge) glVertex3d(c[k][0], c[k][1], c[k][2]);
  glEnd();
}

int run(const Options& o) {
  sg::RankSize rs = sg::rank_size_from_environment(o.rank, o.ranks);
  vr::BlockLayout layout(o.dims, o.block, rs.size);
  Window window(o.width, o.height);
  sg::Parallel parallel(rs, sg::load_cr_functions());

  // The rank's own blocks: voxels, textures, then the voxels are dropped.
  auto t0 = std::chrono::steady_clock::now();
  vr::Field field(o.seed);
  vr::TransferFunction tf;
  const int b = o.block;
  const std::size_t voxels = std::size_t(b) * std::size_t(b) * std::size_t(b);
  std::vector<float> density(voxels);
  std::vector<std::uint8_t> rgba(voxels * 4);
  std::vector<OwnedBlock> owned(layout.blocks().size());
  const sg::Box local{{0, 0, 0}, {double(b), double(b), double(b)}};
  std::size_t texture_bytes = 0;
  std::vector<int> mine = layout.owned_by(rs.rank);
  for (int index : mine) {
    const vr::Block& blk = layout.blocks()[std::size_t(index)];
    field.fill(blk.origin, {b, b, b}, density.data());
    tf.apply(density.data(), voxels, rgba.data());
    OwnedBlock& ob = owned[std::size_t(index)];
    ob.full = std::make_unique<sg::Octmesh>(std::array<int, 3>{b, b, b}, rgba.data(), local);
    texture_bytes += ob.full->texture_bytes();
    if (o.lod) {
      int r = b / kLodFactor;
      std::vector<std::uint8_t> small =
          sg::downsample_premultiplied({b, b, b}, rgba.data(), kLodFactor);
      ob.reduced = std::make_unique<sg::Octmesh>(std::array<int, 3>{r, r, r}, small.data(), local);
      texture_bytes += ob.reduced->texture_bytes();
    }
  }
  double generate_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The tree (every rank builds all of it; only owners get draw callbacks):
  //   root - model - outline (rank 0, opaque)
  //                - blocks (render order: back to front) - block 0 .. block N-1 (transparent)
  sg::Node root("root");
  sg::Node& model = root.add_child("model");
  const sg::Box whole{{0, 0, 0}, {double(o.dims[0]), double(o.dims[1]), double(o.dims[2])}};
  if (o.outline) {
    sg::Node& outline = model.add_child("outline");
    outline.owner = 0;
    outline.pass = sg::Pass::kOpaque;
    outline.bounds = whole;
    if (rs.rank == 0) outline.draw = [&](const sg::DrawContext&) { draw_outline(o.dims); };
  }
  sg::Node& blocks = model.add_child("blocks");
  blocks.render_order = sg::back_to_front;
  Counters counters;
  double lod_distance2 = 0;  // squared, in voxels; set per frame
  for (const vr::Block& blk : layout.blocks()) {
    sg::Node& n = blocks.add_child("block " + std::to_string(blk.index));
    n.transform = sg::Mat4::translate(blk.bounds.min);
    n.owner = blk.owner;
    n.pass = sg::Pass::kTransparent;
    n.bounds = local;
    if (blk.owner != rs.rank) continue;
    OwnedBlock* ob = &owned[std::size_t(blk.index)];
    n.draw = [ob, &counters, &lod_distance2, local](const sg::DrawContext& ctx) {
      bool far = ob->reduced && sg::length_squared(local.center() - ctx.eye) > lod_distance2;
      if (far) {
        ob->reduced->draw(ctx.eye);
        ++counters.reduced;
      } else {
        ob->full->draw(ctx.eye);
        ++counters.full;
      }
    };
  }

  sg::Renderer renderer(parallel);
  renderer.scene.color = {0.02f, 0.02f, 0.05f, 1.0f};
  renderer.bbox_hints = o.bbox;
  const bool bbox_on = o.bbox && parallel.has_bbox();

  std::printf(
      "start rank=%d ranks=%d dims=%d,%d,%d block=%d blocks=%zu grid=%d,%d,%d owned=%zu "
      "texture_bytes=%zu lod=%s sync=%s bbox=%s generate_seconds=%.3f\n",
      rs.rank, rs.size, o.dims[0], o.dims[1], o.dims[2], b, layout.blocks().size(),
      layout.grid()[0], layout.grid()[1], layout.grid()[2], mine.size(), texture_bytes,
      o.lod ? "on" : "off", parallel.synchronizing() ? "cr" : "none", bbox_on ? "on" : "off",
      generate_seconds);
  std::fflush(stdout);

  // The longest side spans one unit, centred at the origin, seen from a little above.
  const double longest = std::max({o.dims[0], o.dims[1], o.dims[2]});
  const sg::Mat4 centre = sg::Mat4::scale({1 / longest, 1 / longest, 1 / longest}) *
                          sg::Mat4::translate(whole.center() * -1.0);
  sg::Camera camera;
  camera.projection = sg::Mat4::perspective(30, double(o.width) / o.height, 0.5, 6.0);
  camera.view = sg::Mat4::translate({0, 0, -2.6}) * sg::Mat4::rotate(20, {1, 0, 0});
  camera.viewport[2] = o.width;
  camera.viewport[3] = o.height;

  auto start = std::chrono::steady_clock::now();
  for (int f = 0; f < o.frames; ++f) {
    auto frame_start = std::chrono::steady_clock::now();
    double angle = 360.0 * f / o.frames;
    model.transform = sg::Mat4::rotate(angle, {0, 1, 0}) * centre;
    // Far means farther from the eye than the volume's centre (times --lod-factor).
    sg::Vec3 eye = (camera.view * model.transform).inverse().transform_point({0, 0, 0});
    lod_distance2 = length_squared(whole.center() - eye) * o.lod_factor * o.lod_factor;
    counters = {};
    bool last = f + 1 == o.frames;
    std::string png_error;
    sg::FrameStats stats = renderer.render_frame(root, camera, window.dpy, window.win, [&] {
      if (!last || o.png.empty() || rs.rank != 0) return;
      tessera::png::Image img(uint32_t(o.width), uint32_t(o.height));
      glReadBuffer(GL_BACK);
      glPixelStorei(GL_PACK_ALIGNMENT, 1);
      glReadPixels(0, 0, o.width, o.height, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
      img.flip_vertical();
      if (!tessera::png::write(o.png, img, tessera::png::Channels::kRgb, &png_error) &&
          png_error.empty())
        png_error = "cannot write " + o.png;
    });
    if (!png_error.empty()) throw std::runtime_error(png_error);
    if (GLenum e = glGetError(); e != GL_NO_ERROR)
      throw std::runtime_error("GL error " + std::to_string(e) + " in frame " + std::to_string(f));
    double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - frame_start).count();
    std::printf("frame index=%d angle=%.1f drawn=%d full=%d reduced=%d barriers=%d seconds=%.3f\n",
                f, angle, counters.full + counters.reduced, counters.full, counters.reduced,
                stats.barriers, seconds);
    std::fflush(stdout);
  }
  double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("end frames=%d seconds=%.3f\n", o.frames, total);
  // The textures go while the context is still current.
  owned.clear();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tessera-volren: %s\n", e.what());
    return 1;
  }
}
