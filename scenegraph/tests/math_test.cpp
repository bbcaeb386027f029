#include <gtest/gtest.h>

#include "tessera/scenegraph/math.h"

namespace sg = tessera::scenegraph;

namespace {

void expect_near(const sg::Mat4& a, const sg::Mat4& b, double tol) {
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(a.m[std::size_t(i)], b.m[std::size_t(i)], tol) << i;
}

}  // namespace

TEST(SceneGraphMath, InverseUndoesTheTransform) {
  sg::Mat4 m = sg::Mat4::translate({0, 0, -2.6}) * sg::Mat4::rotate(20, {1, 0, 0}) *
               sg::Mat4::rotate(140, {0, 1, 0}) *
               sg::Mat4::scale({1 / 640.0, 1 / 640.0, 1 / 640.0}) *
               sg::Mat4::translate({-320, -128, -128});
  expect_near(m * m.inverse(), sg::Mat4::identity(), 1e-12);
  sg::Vec3 p{17, -3, 250};
  sg::Vec3 q = m.inverse().transform_point(m.transform_point(p));
  EXPECT_NEAR(q.x, p.x, 1e-9);
  EXPECT_NEAR(q.y, p.y, 1e-9);
  EXPECT_NEAR(q.z, p.z, 1e-9);
}

TEST(SceneGraphMath, RotateAboutYTurnsXTowardMinusZ) {
  sg::Vec3 p = sg::Mat4::rotate(90, {0, 1, 0}).transform_point({1, 0, 0});
  EXPECT_NEAR(p.x, 0, 1e-15);
  EXPECT_NEAR(p.z, -1, 1e-15);
}

TEST(SceneGraphMath, PerspectiveMapsNearAndFarPlanes) {
  sg::Mat4 p = sg::Mat4::perspective(30, 1, 0.5, 6);
  EXPECT_NEAR(p.transform_point({0, 0, -0.5}).z, -1, 1e-12);
  EXPECT_NEAR(p.transform_point({0, 0, -6}).z, 1, 1e-12);
  EXPECT_THROW(sg::Mat4::perspective(30, 1, 0, 6), std::runtime_error);
}

TEST(SceneGraphMath, SingularInverseThrows) {
  EXPECT_THROW(sg::Mat4::scale({1, 0, 1}).inverse(), std::runtime_error);
}
