#include <gtest/gtest.h>

#include <cmath>

#include "tessera/scenegraph/octmesh.h"

namespace sg = tessera::scenegraph;

TEST(SceneGraphOctmesh, SlicesGoBackToFrontAlongTheDominantAxis) {
  const sg::Box box{{0, 0, 0}, {64, 64, 64}};
  struct Case {
    sg::Vec3 eye;
    std::size_t axis;
  };
  for (Case c : {Case{{32, 20, 900}, 2}, Case{{32, 20, -900}, 2}, Case{{-700, 40, 100}, 0},
                 Case{{10, 500, 30}, 1}, Case{{700, -30, 100}, 0}}) {
    std::vector<sg::Slice> s = sg::octmesh_slices({64, 64, 64}, box, c.eye);
    ASSERT_EQ(s.size(), 64u);
    double prev = 1e300;
    for (const sg::Slice& slice : s) {
      // A slice is a plane of constant coordinate along the axis.
      double pos = slice.vertex[0][c.axis];
      for (const sg::Vec3& v : slice.vertex) EXPECT_EQ(v[c.axis], pos);
      double d = std::abs(pos - c.eye[c.axis]);
      EXPECT_LT(d, prev);
      prev = d;
      // Through texel centres.
      double t = slice.texcoord[0][c.axis] * 64 - 0.5;
      EXPECT_NEAR(t, std::round(t), 1e-9);
    }
  }
}

TEST(SceneGraphOctmesh, SliceCountFollowsTheTexture) {
  // A reduced texture (each axis /4) fills the same box with a quarter of the slices.
  const sg::Box box{{0, 0, 0}, {64, 64, 64}};
  EXPECT_EQ(sg::octmesh_slices({16, 16, 16}, box, {32, 32, 500}).size(), 16u);
  EXPECT_EQ(sg::octmesh_slices({8, 4, 2}, box, {900, 32, 32}).size(), 8u);
  auto s = sg::octmesh_slices({16, 16, 16}, box, {32, 32, 500});
  EXPECT_DOUBLE_EQ(s.front().vertex[0].z, 2.0);  // the far slice, at the first texel centre
  EXPECT_DOUBLE_EQ(s.back().vertex[0].z, 62.0);
}

TEST(SceneGraphOctmesh, CorrectedAlphaComposesLikeTheSlicesItReplaces) {
  EXPECT_FLOAT_EQ(sg::corrected_alpha(0, 4), 0);
  EXPECT_FLOAT_EQ(sg::corrected_alpha(1, 4), 1);
  EXPECT_FLOAT_EQ(sg::corrected_alpha(0.5f, 4), 0.9375f);
  EXPECT_FLOAT_EQ(sg::corrected_alpha(0.3f, 1), 0.3f);
  for (float a : {0.01f, 0.1f, 0.37f, 0.8f}) {
    // Four "over" layers of a on nothing: what one corrected layer must give.
    float acc = 0;
    for (int i = 0; i < 4; ++i) acc = a + acc * (1 - a);
    EXPECT_NEAR(sg::corrected_alpha(a, 4), acc, 1e-6) << a;
    EXPECT_GT(sg::corrected_alpha(a, 4), a);
  }
  EXPECT_THROW(sg::corrected_alpha(0.5f, 0), std::runtime_error);
}

TEST(SceneGraphOctmesh, DownsampleAveragesAndCorrects) {
  // A uniform premultiplied texel (60, 30, 0, 90): the same everywhere after, with the
  // corrected alpha and the colour / alpha ratio kept.
  std::vector<std::uint8_t> in(std::size_t(8 * 8 * 8 * 4));
  for (std::size_t i = 0; i < in.size(); i += 4) {
    in[i] = 60;
    in[i + 1] = 30;
    in[i + 2] = 0;
    in[i + 3] = 90;
  }
  std::vector<std::uint8_t> out = sg::downsample_premultiplied({8, 8, 8}, in.data(), 4);
  ASSERT_EQ(out.size(), std::size_t(2 * 2 * 2 * 4));
  float a = 90 / 255.0f, ac = 1 - std::pow(1 - a, 4.0f);
  for (std::size_t i = 0; i < out.size(); i += 4) {
    EXPECT_EQ(out[i + 3], std::lround(ac * 255));
    EXPECT_NEAR(out[i], 60 * ac / a, 0.5 + 1e-3);
    EXPECT_NEAR(out[i + 1], 30 * ac / a, 0.5 + 1e-3);
    EXPECT_EQ(out[i + 2], 0);
  }
  // Half the texels of each 4x4x4 group empty: the mean alpha halves before correction.
  for (std::size_t t = 0; t < in.size() / 4; ++t)
    if ((t % 8) % 2 == 1)
      for (int c = 0; c < 4; ++c) in[t * 4 + std::size_t(c)] = 0;
  out = sg::downsample_premultiplied({8, 8, 8}, in.data(), 4);
  float half = 45 / 255.0f;
  EXPECT_EQ(out[3], std::lround((1 - std::pow(1 - half, 4.0f)) * 255));
  // Premultiplied colour never exceeds alpha.
  for (std::size_t i = 0; i < out.size(); i += 4)
    for (int c = 0; c < 3; ++c) EXPECT_LE(out[i + std::size_t(c)], out[i + 3]);
  EXPECT_THROW(sg::downsample_premultiplied({8, 8, 6}, in.data(), 4), std::runtime_error);
}
