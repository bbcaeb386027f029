// The frame renderer: scene parameters (the framebuffer clear) applied by rank 0, an opaque
// then a transparent depth-first traversal, barriers that order the ranks' streams on the
// servers, and the swap.
//
// One frame on every rank, in stream order:
//   rank 0: clear                      all ranks: barrier kClear
//   all ranks: opaque pass             all ranks: barrier kPass
//   all ranks: transparent pass, with barrier kOrder before each owned node whose owner
//              differs from the previous owned node's
//   all ranks: barrier kSwap, the before-swap hook, glXSwapBuffers
// Every rank must render every frame (the server combines the ranks' swaps of a window).
#pragma once

#include <GL/glx.h>

#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include "tessera/scenegraph/math.h"
#include "tessera/scenegraph/node.h"
#include "tessera/scenegraph/parallel.h"

namespace tessera::scenegraph {

// The barrier names, offsets from Renderer's base name.
enum class BarrierId : GLuint { kClear = 1, kPass = 2, kOrder = 3, kSwap = 4 };

// OpenRM's "framebuffer clear" scene parameter.
struct SceneParams {
  bool clear_color = true;
  std::array<float, 4> color{0, 0, 0, 1};
  bool clear_depth = true;
  double depth = 1.0;
};

struct Camera {
  Mat4 projection;
  Mat4 view;  // world to eye
  int viewport[4] = {0, 0, 1, 1};
};

// One step of a pass: draw a node (its modelview and the eye in its coordinates), or
// execute a barrier.
struct Step {
  enum Kind { kDraw, kBarrier } kind = kDraw;
  BarrierId barrier = BarrierId::kOrder;
  const Node* node = nullptr;
  Mat4 modelview;
  Vec3 eye;
};

// The steps of one pass over `root` for `rank` of `size`, without touching GL. Every rank
// gets the same barriers in the same places as long as the trees agree on owned nodes and
// render orders. Throws std::runtime_error for an owner outside [0, size) or a render-order
// callback that does not return a permutation of the children.
std::vector<Step> plan_pass(const Node& root, const Mat4& view, Pass pass, int rank, int size);

struct FrameStats {
  int draws = 0;     // draw callbacks run by this rank
  int barriers = 0;  // barriers this rank executed (0 with one rank)
};

class Renderer {
 public:
  static constexpr GLuint kDefaultBarrierBase = 0x53470000;  // "SG"

  // Creates the barriers; the GL context must be current. Barrier names are
  // barrier_base + BarrierId, the same on every rank.
  explicit Renderer(const Parallel& parallel, GLuint barrier_base = kDefaultBarrierBase);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  SceneParams scene;
  // Give node bounds to tilesort (GL_OBJECT_BBOX_CR) around their draw callbacks.
  bool bbox_hints = true;

  // Renders and swaps one frame. before_swap runs on every rank after the swap barrier, so
  // there every rank's drawing of the frame precedes it in the servers' order (a readback
  // of the back buffer sees the whole frame).
  FrameStats render_frame(const Node& root, const Camera& camera, Display* dpy,
                          GLXDrawable drawable, const std::function<void()>& before_swap = {});

  GLuint barrier_name(BarrierId id) const { return base_ + static_cast<GLuint>(id); }

 private:
  void barrier(BarrierId id, FrameStats& stats) const;
  void run(const std::vector<Step>& steps, Pass pass, FrameStats& stats) const;

  const Parallel& parallel_;
  GLuint base_;
};

}  // namespace tessera::scenegraph
