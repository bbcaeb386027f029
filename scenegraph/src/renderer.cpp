#include "tessera/scenegraph/renderer.h"

#include <GL/gl.h>

#include <stdexcept>
#include <string>

namespace tessera::scenegraph {

namespace {

struct Planner {
  Pass pass;
  int rank;
  int size;
  std::vector<Step>& out;
  int last_owner = Node::kAnyRank;

  void visit(const Node& node, const Mat4& parent) {
    Mat4 mv = parent * node.transform;
    if (node.owner != Node::kAnyRank) {
      if (node.owner < 0 || node.owner >= size)
        throw std::runtime_error("node '" + node.name() + "' is owned by rank " +
                                 std::to_string(node.owner) + ", but there are " +
                                 std::to_string(size) + " ranks");
      // Only blending cares about order; opaque draws are settled by the depth test. The
      // node's pass, unlike its callback, is known on every rank.
      if (pass == Pass::kTransparent && node.pass == Pass::kTransparent) {
        if (last_owner != Node::kAnyRank && last_owner != node.owner) {
          Step s;
          s.kind = Step::kBarrier;
          s.barrier = BarrierId::kOrder;
          out.push_back(s);
        }
        last_owner = node.owner;
      }
      if (node.owner != rank) return;
    }
    bool draws = node.draw && node.pass == pass;
    if (!draws && node.children().empty()) return;
    Vec3 eye;
    if (draws || node.render_order) eye = mv.inverse().transform_point({0, 0, 0});
    if (draws) {
      Step s;
      s.kind = Step::kDraw;
      s.node = &node;
      s.modelview = mv;
      s.eye = eye;
      out.push_back(s);
    }
    const auto& kids = node.children();
    if (!node.render_order) {
      for (const auto& c : kids) visit(*c, mv);
      return;
    }
    std::vector<std::size_t> order = node.render_order(node, eye);
    std::vector<bool> seen(kids.size(), false);
    bool ok = order.size() == kids.size();
    for (std::size_t i : order) {
      if (!ok) break;
      ok = i < kids.size() && !seen[i];
      if (ok) seen[i] = true;
    }
    if (!ok)
      throw std::runtime_error("node '" + node.name() + "': the render-order callback returned " +
                               std::to_string(order.size()) + " indices that are not a " +
                               "permutation of its " + std::to_string(kids.size()) + " children");
    for (std::size_t i : order) visit(*kids[i], mv);
  }
};

}  // namespace

std::vector<Step> plan_pass(const Node& root, const Mat4& view, Pass pass, int rank, int size) {
  std::vector<Step> steps;
  Planner p{pass, rank, size, steps};
  p.visit(root, view);
  return steps;
}

Renderer::Renderer(const Parallel& parallel, GLuint barrier_base)
    : parallel_(parallel), base_(barrier_base) {
  for (BarrierId id : {BarrierId::kClear, BarrierId::kPass, BarrierId::kOrder, BarrierId::kSwap})
    parallel_.barrier_create(barrier_name(id));
}

Renderer::~Renderer() {
  for (BarrierId id : {BarrierId::kClear, BarrierId::kPass, BarrierId::kOrder, BarrierId::kSwap})
    parallel_.barrier_destroy(barrier_name(id));
}

void Renderer::barrier(BarrierId id, FrameStats& stats) const {
  if (!parallel_.synchronizing()) return;
  parallel_.barrier_exec(barrier_name(id));
  ++stats.barriers;
}

void Renderer::run(const std::vector<Step>& steps, Pass pass, FrameStats& stats) const {
  DrawContext ctx;
  ctx.rank = parallel_.rank();
  ctx.size = parallel_.size();
  ctx.pass = pass;
  for (const Step& s : steps) {
    if (s.kind == Step::kBarrier) {
      barrier(s.barrier, stats);
      continue;
    }
    glLoadMatrixd(s.modelview.data());
    bool hint = bbox_hints && s.node->bounds && parallel_.has_bbox();
    if (hint) {
      const Box& b = *s.node->bounds;
      const double box[6] = {b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z};
      parallel_.object_bbox(box);
    }
    ctx.modelview = s.modelview;
    ctx.eye = s.eye;
    s.node->draw(ctx);
    if (hint) parallel_.object_bbox_reset();
    ++stats.draws;
  }
}

FrameStats Renderer::render_frame(const Node& root, const Camera& camera, Display* dpy,
                                  GLXDrawable drawable, const std::function<void()>& before_swap) {
  // Plan both passes first: a bad tree fails before anything of the frame is sent.
  int rank = parallel_.rank(), size = parallel_.size();
  std::vector<Step> opaque = plan_pass(root, camera.view, Pass::kOpaque, rank, size);
  std::vector<Step> transparent = plan_pass(root, camera.view, Pass::kTransparent, rank, size);

  FrameStats stats;
  glViewport(camera.viewport[0], camera.viewport[1], camera.viewport[2], camera.viewport[3]);
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(camera.projection.data());
  glMatrixMode(GL_MODELVIEW);

  if (rank == 0) {
    GLbitfield mask = 0;
    if (scene.clear_color) {
      glClearColor(scene.color[0], scene.color[1], scene.color[2], scene.color[3]);
      mask |= GL_COLOR_BUFFER_BIT;
    }
    if (scene.clear_depth) {
      glClearDepth(scene.depth);
      glDepthMask(GL_TRUE);
      mask |= GL_DEPTH_BUFFER_BIT;
    }
    if (mask) glClear(mask);
  }
  barrier(BarrierId::kClear, stats);

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  run(opaque, Pass::kOpaque, stats);
  barrier(BarrierId::kPass, stats);

  // Transparent surfaces test against the opaque ones but do not hide each other: their
  // order alone decides the blend.
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  run(transparent, Pass::kTransparent, stats);
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);

  barrier(BarrierId::kSwap, stats);
  if (before_swap) before_swap();
  glXSwapBuffers(dpy, drawable);
  return stats;
}

}  // namespace tessera::scenegraph
