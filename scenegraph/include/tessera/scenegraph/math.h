// Small double-precision vector and matrix types for the scene graph. Double precision, and
// one fixed order of operations, because every rank must compute bit-identical views and
// orders from the same inputs: the parallel image is only independent of the number of ranks
// if every rank sorts and slices exactly alike.
#pragma once

#include <array>
#include <cstddef>

namespace tessera::scenegraph {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  double operator[](std::size_t i) const { return i == 0 ? x : i == 1 ? y : z; }
  double& operator[](std::size_t i) { return i == 0 ? x : i == 1 ? y : z; }
  friend Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
  friend bool operator==(const Vec3&, const Vec3&) = default;
};

inline double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline double length_squared(Vec3 a) {
  return dot(a, a);
}

// An axis-aligned box.
struct Box {
  Vec3 min, max;
  Vec3 center() const { return (min + max) * 0.5; }
  friend bool operator==(const Box&, const Box&) = default;
};

// A 4x4 matrix, column-major as OpenGL takes it (m[column * 4 + row]).
struct Mat4 {
  std::array<double, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

  double operator()(int row, int col) const { return m[std::size_t(col * 4 + row)]; }
  double& operator()(int row, int col) { return m[std::size_t(col * 4 + row)]; }
  const double* data() const { return m.data(); }

  static Mat4 identity() { return {}; }
  static Mat4 translate(Vec3 t);
  static Mat4 scale(Vec3 s);
  // Rotation by `degrees` about the axis (x, y, z), as glRotated.
  static Mat4 rotate(double degrees, Vec3 axis);
  // As glFrustum / gluPerspective.
  static Mat4 perspective(double fovy_degrees, double aspect, double near, double far);

  friend Mat4 operator*(const Mat4& a, const Mat4& b);
  friend bool operator==(const Mat4&, const Mat4&) = default;

  // The point p transformed (w = 1, divided by the resulting w).
  Vec3 transform_point(Vec3 p) const;
  // The inverse; throws std::runtime_error for a singular matrix.
  Mat4 inverse() const;
};

}  // namespace tessera::scenegraph
