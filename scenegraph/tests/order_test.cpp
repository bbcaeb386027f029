// The global back-to-front order of blocks and the barriers that keep it across ranks.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <set>

#include "tessera/scenegraph/node.h"
#include "tessera/scenegraph/renderer.h"
#include "volume.h"

namespace sg = tessera::scenegraph;
namespace vr = tessera::volren;

namespace {

// The volren tree for one rank: an outline owned by rank 0 (opaque) and one transparent
// node per block, drawn only by its owner.
struct Tree {
  sg::Node root{"root"};
  sg::Node* blocks = nullptr;
};

std::unique_ptr<Tree> build(const vr::BlockLayout& layout, int rank) {
  auto t = std::make_unique<Tree>();
  sg::Node& model = t->root.add_child("model");
  model.transform = sg::Mat4::rotate(35, {0, 1, 0}) * sg::Mat4::translate({-96, -32, -32});
  sg::Node& outline = model.add_child("outline");
  outline.owner = 0;
  if (rank == 0) outline.draw = [](const sg::DrawContext&) {};
  sg::Node& blocks = model.add_child("blocks");
  blocks.render_order = sg::back_to_front;
  double b = layout.block_size();
  for (const vr::Block& blk : layout.blocks()) {
    sg::Node& n = blocks.add_child("block " + std::to_string(blk.index));
    n.transform = sg::Mat4::translate(blk.bounds.min);
    n.owner = blk.owner;
    n.pass = sg::Pass::kTransparent;
    n.bounds = sg::Box{{0, 0, 0}, {b, b, b}};
    if (blk.owner == rank) n.draw = [](const sg::DrawContext&) {};
  }
  t->blocks = &blocks;
  return t;
}

int block_of(const sg::Step& s) {
  return std::stoi(s.node->name().substr(6));
}

const sg::Mat4 kView = sg::Mat4::translate({0, 0, -400}) * sg::Mat4::rotate(20, {1, 0, 0});

}  // namespace

TEST(SceneGraphOrder, FartherBlocksComeFirst) {
  vr::BlockLayout layout({640, 256, 256}, 64, 1);
  auto t = build(layout, 0);
  for (sg::Vec3 eye :
       {sg::Vec3{-500, 100, 900}, sg::Vec3{2000, -40, 10}, sg::Vec3{320, 900, 128}}) {
    std::vector<std::size_t> order = sg::back_to_front(*t->blocks, eye);
    ASSERT_EQ(order.size(), 160u);
    std::set<std::size_t> all(order.begin(), order.end());
    EXPECT_EQ(all.size(), 160u);
    double prev = 1e300;
    for (std::size_t i : order) {
      double d = sg::length_squared(layout.blocks()[i].bounds.center() - eye);
      EXPECT_LE(d, prev) << "block " << i;
      prev = d;
    }
  }
}

TEST(SceneGraphOrder, FaceNeighboursAreDrawnFarSideFirst) {
  // The order is a visibility order: of two blocks sharing a face, the one on the far side
  // of the face from the eye is drawn first.
  vr::BlockLayout layout({256, 128, 192}, 64, 1);
  auto t = build(layout, 0);
  const auto& g = layout.grid();
  for (sg::Vec3 eye : {sg::Vec3{-50, 60, -700}, sg::Vec3{130, 500, 97}, sg::Vec3{900, 70, 50}}) {
    std::vector<std::size_t> order = sg::back_to_front(*t->blocks, eye);
    std::vector<std::size_t> position(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) position[order[k]] = k;
    for (const vr::Block& a : layout.blocks())
      for (std::size_t axis = 0; axis < 3; ++axis) {
        int cell[3] = {a.origin[0] / 64, a.origin[1] / 64, a.origin[2] / 64};
        if (cell[axis] + 1 >= g[axis]) continue;
        cell[axis] += 1;
        std::size_t bi = std::size_t(cell[0] + g[0] * (cell[1] + g[1] * cell[2]));
        double face = a.bounds.max[axis];
        bool a_far = eye[axis] > face;  // the eye is beyond b, so a is the far one
        std::size_t ai = std::size_t(a.index);
        if (a_far)
          EXPECT_LT(position[ai], position[bi]) << "blocks " << ai << " " << bi << " axis " << axis;
        else
          EXPECT_LT(position[bi], position[ai]) << "blocks " << ai << " " << bi << " axis " << axis;
      }
  }
}

TEST(SceneGraphOrder, EveryRankComputesTheSameOrder) {
  vr::BlockLayout layout({640, 256, 256}, 64, 5);
  sg::Vec3 eye{-123.5, 77, 1400};
  auto reference = build(layout, 0);
  std::vector<std::size_t> want = sg::back_to_front(*reference->blocks, eye);
  for (int r = 1; r < 5; ++r) {
    auto t = build(layout, r);
    EXPECT_EQ(sg::back_to_front(*t->blocks, eye), want) << "rank " << r;
  }
}

// What the servers do with the ranks' streams: barrier k releases every rank's segment k
// only after all ranks reached it, so the composed order is segment 0 of every rank, then
// segment 1, ... With at most one rank drawing per segment, that order is exact.
TEST(SceneGraphOrder, BarriersComposeTheOneRankOrder) {
  for (int ranks : {1, 2, 3, 7}) {
    vr::BlockLayout layout({640, 256, 256}, 64, ranks);
    auto one = build(vr::BlockLayout({640, 256, 256}, 64, 1), 0);
    std::vector<int> want;
    for (const sg::Step& s : sg::plan_pass(one->root, kView, sg::Pass::kTransparent, 0, 1)) {
      ASSERT_EQ(s.kind, sg::Step::kDraw) << "one rank needs no barriers";
      want.push_back(block_of(s));
    }
    ASSERT_EQ(want.size(), 160u);

    std::vector<std::vector<std::vector<int>>> segments(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r) {
      auto t = build(layout, r);
      auto& segs = segments[std::size_t(r)];
      segs.emplace_back();
      for (const sg::Step& s : sg::plan_pass(t->root, kView, sg::Pass::kTransparent, r, ranks)) {
        if (s.kind == sg::Step::kBarrier) {
          EXPECT_EQ(s.barrier, sg::BarrierId::kOrder);
          segs.emplace_back();
        } else {
          EXPECT_EQ(layout.blocks()[std::size_t(block_of(s))].owner, r);
          segs.back().push_back(block_of(s));
        }
      }
    }
    std::size_t nseg = segments[0].size();
    std::vector<int> composed;
    for (std::size_t k = 0; k < nseg; ++k) {
      int drawing = 0;
      for (int r = 0; r < ranks; ++r) {
        ASSERT_EQ(segments[std::size_t(r)].size(), nseg) << "rank " << r << " of " << ranks;
        const auto& seg = segments[std::size_t(r)][k];
        if (!seg.empty()) ++drawing;
        composed.insert(composed.end(), seg.begin(), seg.end());
      }
      EXPECT_LE(drawing, 1) << "segment " << k << " of " << ranks << " ranks";
    }
    EXPECT_EQ(composed, want) << ranks << " ranks";
    // One barrier where the owner changes along the order, and no more.
    std::size_t changes = 0;
    for (std::size_t k = 1; k < want.size(); ++k)
      if (want[k] % ranks != want[k - 1] % ranks) ++changes;
    EXPECT_EQ(nseg, changes + 1) << ranks << " ranks";
    if (ranks > 1) {
      EXPECT_GT(changes, 0u);
    }
  }
}

TEST(SceneGraphOrder, OpaquePassHasNoOrderBarriers) {
  vr::BlockLayout layout({256, 128, 128}, 64, 3);
  for (int r = 0; r < 3; ++r) {
    auto t = build(layout, r);
    auto steps = sg::plan_pass(t->root, kView, sg::Pass::kOpaque, r, 3);
    for (const auto& s : steps) EXPECT_EQ(s.kind, sg::Step::kDraw);
    // Only rank 0 draws the outline; blocks are transparent.
    EXPECT_EQ(steps.size(), r == 0 ? 1u : 0u);
  }
}

TEST(SceneGraphOrder, DrawGetsTheEyeInItsOwnCoordinates) {
  sg::Node root("root");
  sg::Node& n = root.add_child("n");
  n.transform = sg::Mat4::translate({10, 0, 0});
  n.draw = [](const sg::DrawContext&) {};
  auto steps = sg::plan_pass(root, sg::Mat4::translate({0, 0, -5}), sg::Pass::kOpaque, 0, 1);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_NEAR(steps[0].eye.x, -10, 1e-12);
  EXPECT_NEAR(steps[0].eye.z, 5, 1e-12);
}

TEST(SceneGraphOrder, BadRenderOrderAndOwnersAreErrors) {
  sg::Node root("root");
  root.add_child("a");
  root.add_child("b");
  root.render_order = [](const sg::Node&, const sg::Vec3&) {
    return std::vector<std::size_t>{1, 1};
  };
  try {
    sg::plan_pass(root, {}, sg::Pass::kOpaque, 0, 1);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("permutation"), std::string::npos) << e.what();
  }
  sg::Node r2("root");
  r2.add_child("x").owner = 2;
  try {
    sg::plan_pass(r2, {}, sg::Pass::kTransparent, 0, 2);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'x' is owned by rank 2"), std::string::npos) << e.what();
  }
  sg::Node r3("root");
  r3.add_child("nobounds");
  EXPECT_THROW(sg::back_to_front(r3, {}), std::runtime_error);
}
