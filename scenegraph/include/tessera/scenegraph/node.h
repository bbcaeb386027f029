// Scene graph nodes, in the spirit of OpenRM Scene Graph as Bethel et al. (2003) use it: a
// node has a local transform, children, an optional draw callback in one of two passes, an
// optional render-order callback that orders its children for the current view, optional
// bounds (given to Tessera's tilesort) and an optional owner rank.
//
// A parallel program builds the same tree on every rank: nodes that carry an owner are
// present everywhere (their metadata is replicated), but only the owner draws them. That is
// what lets every rank walk the same nodes in the same order and execute the same barriers.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tessera/scenegraph/math.h"

namespace tessera::scenegraph {

enum class Pass { kOpaque, kTransparent };

const char* pass_name(Pass p);

// What a draw callback gets. The modelview matrix is already loaded into GL.
struct DrawContext {
  int rank = 0;
  int size = 1;
  Pass pass = Pass::kOpaque;
  Mat4 modelview;
  Vec3 eye;  // the eye position in the node's coordinates
};

class Node {
 public:
  // Drawn by any rank whose tree has the callback; takes no part in the ordering barriers.
  static constexpr int kAnyRank = -1;

  using DrawFn = std::function<void(const DrawContext&)>;
  // Given the eye position in this node's coordinates, the order in which to draw the
  // children: a permutation of 0..children().size()-1.
  using RenderOrderFn = std::function<std::vector<std::size_t>(const Node&, const Vec3& eye)>;

  explicit Node(std::string name = {}) : name_(std::move(name)) {}
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const std::string& name() const { return name_; }

  // Maps this node's coordinates into its parent's.
  Mat4 transform;
  // Which rank draws this subtree (kAnyRank: every rank that has something to draw). In the
  // transparent pass, before an owned transparent node whose owner differs from the
  // previous such node's, all ranks execute the renderer's order barrier. Owner and pass
  // must be set alike on every rank (the draw callback only on the owner).
  int owner = kAnyRank;
  // The pass the draw callback belongs to.
  Pass pass = Pass::kOpaque;
  // What the draw callback covers, in this node's coordinates. Given to tilesort as
  // GL_OBJECT_BBOX_CR around the callback, and used by back_to_front().
  std::optional<Box> bounds;
  DrawFn draw;
  RenderOrderFn render_order;

  Node& add_child(std::unique_ptr<Node> child);
  Node& add_child(std::string name) { return add_child(std::make_unique<Node>(std::move(name))); }
  const std::vector<std::unique_ptr<Node>>& children() const { return children_; }

 private:
  std::string name_;
  std::vector<std::unique_ptr<Node>> children_;
};

// A render-order callback for children with bounds: farthest first, by the distance from
// the eye (in the parent's coordinates) to the centre of each child's bounds; equal
// distances by child index. For congruent boxes on a regular grid (a block decomposition)
// this is a correct back-to-front order for any eye outside them: along any ray the boxes
// it crosses are entered through shared faces, each crossing moves away from the eye, and
// moving a box centre one cell along an axis away from the eye increases its distance.
// Throws std::runtime_error naming a child without bounds.
std::vector<std::size_t> back_to_front(const Node& parent, const Vec3& eye);

}  // namespace tessera::scenegraph
