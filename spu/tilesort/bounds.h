#pragma once

// Where geometry lands: object-space bounding boxes, the modelview and projection matrices
// the program sets (tracked here so that bounds can be transformed without asking a
// server), and the step from a box to window coordinates.

#include <array>
#include <vector>

namespace tessera::tilesort {

using Mat4 = std::array<double, 16>;  // column-major, as GL

Mat4 identity();
Mat4 multiply(const Mat4& a, const Mat4& b);  // a * b

struct Box {
  double lo[3] = {1e300, 1e300, 1e300};
  double hi[3] = {-1e300, -1e300, -1e300};
  bool empty() const { return lo[0] > hi[0]; }
  void add(double x, double y, double z) {
    if (x < lo[0]) lo[0] = x;
    if (y < lo[1]) lo[1] = y;
    if (z < lo[2]) lo[2] = z;
    if (x > hi[0]) hi[0] = x;
    if (y > hi[1]) hi[1] = y;
    if (z > hi[2]) hi[2] = z;
  }
  void add(const Box& b) {
    if (b.empty()) return;
    add(b.lo[0], b.lo[1], b.lo[2]);
    add(b.hi[0], b.hi[1], b.hi[2]);
  }
};

// A window-space extent, in (possibly fractional) window pixels; `all` when unknowable (a
// corner behind the eye, a vertex shader): such geometry goes to every tile.
struct WindowBox {
  bool all = false;
  bool none = true;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  void add(const WindowBox& o);
};

// GL's matrix stacks as far as bounds need them: modelview and projection. The other modes
// (texture, color) are followed only so that their operations are not mistaken for these.
class MatrixState {
 public:
  enum Mode { kModelview = 0, kProjection = 1, kOther = 2 };
  MatrixState();
  void mode(unsigned int gl_mode);
  unsigned int gl_mode() const { return gl_mode_; }
  void load(const Mat4& m);
  void mult(const Mat4& m);
  void push();
  void pop();
  const Mat4& modelview() const { return stacks_[kModelview].back(); }
  const Mat4& projection() const { return stacks_[kProjection].back(); }

  // After commands that may have changed any matrix and the matrix mode in ways not seen
  // here (lists that cannot be known): the tops are unknown until loaded again, the mode
  // until set again, and while the mode is unknown every operation leaves every top unknown.
  void forget();
  bool known(Mode m) const { return known_[m].back() != 0; }
  bool known() const { return known(kModelview) && known(kProjection); }
  bool mode_known() const { return mode_known_; }

  static Mat4 translate(double x, double y, double z);
  static Mat4 scale(double x, double y, double z);
  static Mat4 rotate(double degrees, double x, double y, double z);
  static Mat4 ortho(double l, double r, double b, double t, double n, double f);
  static Mat4 frustum(double l, double r, double b, double t, double n, double f);

 private:
  Mode mode_ = kModelview;
  unsigned int gl_mode_ = 0x1700;  // GL_MODELVIEW
  std::array<std::vector<Mat4>, 3> stacks_;
  std::array<std::vector<char>, 3> known_;  // per stack entry
  bool mode_known_ = true;
  void forget_tops();
};

// Transforms an object-space box by projection * modelview and the viewport (x, y, w, h in
// window pixels) into a window box.
WindowBox to_window(const Box& box, const Mat4& projection, const Mat4& modelview,
                    const double viewport[4]);

}  // namespace tessera::tilesort
