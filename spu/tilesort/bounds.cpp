#include "bounds.h"

#include <algorithm>
#include <cmath>

namespace tessera::tilesort {

Mat4 identity() {
  return Mat4{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[c * 4 + k];
      r[c * 4 + row] = s;
    }
  return r;
}

void WindowBox::add(const WindowBox& o) {
  if (o.all) all = true;
  if (o.none) return;
  if (none) {
    *this = WindowBox{all, false, o.x0, o.y0, o.x1, o.y1};
    return;
  }
  x0 = std::min(x0, o.x0);
  y0 = std::min(y0, o.y0);
  x1 = std::max(x1, o.x1);
  y1 = std::max(y1, o.y1);
}

MatrixState::MatrixState() {
  for (auto& s : stacks_) s.assign(1, identity());
  for (auto& k : known_) k.assign(1, 1);
}

void MatrixState::mode(unsigned int gl_mode) {
  gl_mode_ = gl_mode;
  mode_known_ = true;
  mode_ = gl_mode == 0x1700 ? kModelview : gl_mode == 0x1701 ? kProjection : kOther;
}

void MatrixState::forget() {
  mode_known_ = false;
  forget_tops();
}

void MatrixState::forget_tops() {
  for (auto& k : known_) k.back() = 0;
}

void MatrixState::load(const Mat4& m) {
  if (!mode_known_) return forget_tops();
  stacks_[mode_].back() = m;
  known_[mode_].back() = 1;
}

void MatrixState::mult(const Mat4& m) {
  if (!mode_known_) return forget_tops();
  stacks_[mode_].back() = multiply(stacks_[mode_].back(), m);
}

void MatrixState::push() {
  if (!mode_known_) return forget_tops();
  // GL refuses to push past its stack depth (32 for modelview); this follows without limit,
  // as the refused push leaves GL's top where it was and so does ours after the pop.
  stacks_[mode_].push_back(stacks_[mode_].back());
  known_[mode_].push_back(known_[mode_].back());
}

void MatrixState::pop() {
  if (!mode_known_) return forget_tops();
  if (stacks_[mode_].size() > 1) {
    stacks_[mode_].pop_back();
    known_[mode_].pop_back();
  }
}

Mat4 MatrixState::translate(double x, double y, double z) {
  Mat4 m = identity();
  m[12] = x;
  m[13] = y;
  m[14] = z;
  return m;
}

Mat4 MatrixState::scale(double x, double y, double z) {
  Mat4 m = identity();
  m[0] = x;
  m[5] = y;
  m[10] = z;
  return m;
}

Mat4 MatrixState::rotate(double degrees, double x, double y, double z) {
  double len = std::sqrt(x * x + y * y + z * z);
  if (len == 0) return identity();
  x /= len;
  y /= len;
  z /= len;
  double a = degrees * M_PI / 180.0, c = std::cos(a), s = std::sin(a), t = 1 - c;
  return Mat4{t * x * x + c,
              t * x * y + s * z,
              t * x * z - s * y,
              0,
              t * x * y - s * z,
              t * y * y + c,
              t * y * z + s * x,
              0,
              t * x * z + s * y,
              t * y * z - s * x,
              t * z * z + c,
              0,
              0,
              0,
              0,
              1};
}

Mat4 MatrixState::ortho(double l, double r, double b, double t, double n, double f) {
  Mat4 m = identity();
  m[0] = 2 / (r - l);
  m[5] = 2 / (t - b);
  m[10] = -2 / (f - n);
  m[12] = -(r + l) / (r - l);
  m[13] = -(t + b) / (t - b);
  m[14] = -(f + n) / (f - n);
  return m;
}

Mat4 MatrixState::frustum(double l, double r, double b, double t, double n, double f) {
  Mat4 m{};
  m[0] = 2 * n / (r - l);
  m[5] = 2 * n / (t - b);
  m[8] = (r + l) / (r - l);
  m[9] = (t + b) / (t - b);
  m[10] = -(f + n) / (f - n);
  m[11] = -1;
  m[14] = -2 * f * n / (f - n);
  return m;
}

WindowBox to_window(const Box& box, const Mat4& projection, const Mat4& modelview,
                    const double vp[4]) {
  WindowBox out;
  if (box.empty()) return out;
  Mat4 m = multiply(projection, modelview);
  bool first = true;
  for (int i = 0; i < 8; ++i) {
    double p[3] = {i & 1 ? box.hi[0] : box.lo[0], i & 2 ? box.hi[1] : box.lo[1],
                   i & 4 ? box.hi[2] : box.lo[2]};
    double c[4];
    for (int row = 0; row < 4; ++row)
      c[row] = m[row] * p[0] + m[4 + row] * p[1] + m[8 + row] * p[2] + m[12 + row];
    // A corner at or behind the eye plane has no window position; clipping would keep some
    // of the box, somewhere: it may land anywhere.
    if (!(c[3] > 1e-9) || !std::isfinite(c[0]) || !std::isfinite(c[1])) {
      out.all = true;
      out.none = false;
      return out;
    }
    double wx = vp[0] + (c[0] / c[3] + 1) * 0.5 * vp[2];
    double wy = vp[1] + (c[1] / c[3] + 1) * 0.5 * vp[3];
    if (first) {
      out.x0 = out.x1 = wx;
      out.y0 = out.y1 = wy;
      first = false;
    } else {
      out.x0 = std::min(out.x0, wx);
      out.x1 = std::max(out.x1, wx);
      out.y0 = std::min(out.y0, wy);
      out.y1 = std::max(out.y1, wy);
    }
  }
  out.none = false;
  // Clipping keeps geometry inside the viewport: nothing is drawn outside it.
  out.x0 = std::max(out.x0, vp[0]);
  out.y0 = std::max(out.y0, vp[1]);
  out.x1 = std::min(out.x1, vp[0] + vp[2]);
  out.y1 = std::min(out.y1, vp[1] + vp[3]);
  if (out.x0 > out.x1 || out.y0 > out.y1) out.none = true;
  return out;
}

}  // namespace tessera::tilesort
