#include "tessera/scenegraph/octmesh.h"

#include <GL/glext.h>
#include <GL/glx.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace tessera::scenegraph {

namespace {

PFNGLTEXIMAGE3DPROC tex_image_3d() {
  // Through glXGetProcAddress: glTexImage3D is GL 1.2, which a libGL need not export.
  static PFNGLTEXIMAGE3DPROC fn = reinterpret_cast<PFNGLTEXIMAGE3DPROC>(
      glXGetProcAddressARB(reinterpret_cast<const GLubyte*>("glTexImage3D")));
  return fn;
}

std::uint8_t to_byte(float v) {
  float c = std::round(v * 255.0f);
  return static_cast<std::uint8_t>(c < 0 ? 0 : c > 255 ? 255 : c);
}

}  // namespace

std::vector<Slice> octmesh_slices(const std::array<int, 3>& texels, const Box& extent,
                                  const Vec3& eye) {
  Vec3 c = extent.center();
  Vec3 d = c - eye;
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(d[std::size_t(a)]) > std::abs(d[std::size_t(axis)])) axis = a;
  int u = (axis + 1) % 3, v = (axis + 2) % 3;
  int n = texels[std::size_t(axis)];
  std::vector<Slice> out;
  out.reserve(std::size_t(n));
  // The eye below the centre along the axis sees the high slices as the far ones.
  bool from_high = eye[std::size_t(axis)] < c[std::size_t(axis)];
  auto ax = std::size_t(axis), au = std::size_t(u), av = std::size_t(v);
  for (int k = 0; k < n; ++k) {
    int i = from_high ? n - 1 - k : k;
    double t = (i + 0.5) / n;
    double pos = extent.min[ax] + (extent.max[ax] - extent.min[ax]) * t;
    Slice s;
    const double uu[4] = {0, 1, 1, 0}, vv[4] = {0, 0, 1, 1};
    for (int corner = 0; corner < 4; ++corner) {
      Vec3 p, tc;
      p[ax] = pos;
      tc[ax] = t;
      p[au] = uu[corner] == 0 ? extent.min[au] : extent.max[au];
      p[av] = vv[corner] == 0 ? extent.min[av] : extent.max[av];
      tc[au] = uu[corner];
      tc[av] = vv[corner];
      s.vertex[std::size_t(corner)] = p;
      s.texcoord[std::size_t(corner)] = tc;
    }
    out.push_back(s);
  }
  return out;
}

Octmesh::Octmesh(const std::array<int, 3>& texels, const std::uint8_t* rgba, const Box& extent)
    : texels_(texels), extent_(extent) {
  for (int n : texels)
    if (n < 1) throw std::runtime_error("octmesh: texture sizes must be 1 or more");
  PFNGLTEXIMAGE3DPROC upload = tex_image_3d();
  if (!upload) throw std::runtime_error("octmesh: this GL has no glTexImage3D");
  while (glGetError() != GL_NO_ERROR) {
  }
  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_3D, texture_);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  upload(GL_TEXTURE_3D, 0, GL_RGBA8, texels[0], texels[1], texels[2], 0, GL_RGBA, GL_UNSIGNED_BYTE,
         rgba);
  glBindTexture(GL_TEXTURE_3D, 0);
  if (GLenum e = glGetError(); e != GL_NO_ERROR)
    throw std::runtime_error("octmesh: glTexImage3D of " + std::to_string(texels[0]) + "x" +
                             std::to_string(texels[1]) + "x" + std::to_string(texels[2]) +
                             " failed with GL error " + std::to_string(e));
}

Octmesh::~Octmesh() {
  if (texture_) glDeleteTextures(1, &texture_);
}

void Octmesh::draw(const Vec3& eye) const {
  glEnable(GL_TEXTURE_3D);
  glBindTexture(GL_TEXTURE_3D, texture_);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
  glBegin(GL_QUADS);
  for (const Slice& s : octmesh_slices(texels_, extent_, eye))
    for (int i = 0; i < 4; ++i) {
      const Vec3& t = s.texcoord[std::size_t(i)];
      const Vec3& p = s.vertex[std::size_t(i)];
      glTexCoord3d(t.x, t.y, t.z);
      glVertex3d(p.x, p.y, p.z);
    }
  glEnd();
  glBindTexture(GL_TEXTURE_3D, 0);
  glDisable(GL_TEXTURE_3D);
}

float corrected_alpha(float alpha, int factor) {
  if (factor < 1) throw std::runtime_error("corrected_alpha: factor must be 1 or more");
  float a = alpha < 0 ? 0 : alpha > 1 ? 1 : alpha;
  return 1.0f - std::pow(1.0f - a, static_cast<float>(factor));
}

std::vector<std::uint8_t> downsample_premultiplied(const std::array<int, 3>& texels,
                                                   const std::uint8_t* rgba, int factor) {
  if (factor < 1) throw std::runtime_error("downsample: factor must be 1 or more");
  for (int n : texels)
    if (n % factor != 0)
      throw std::runtime_error("downsample: factor " + std::to_string(factor) +
                               " does not divide the texture size " + std::to_string(n));
  const int nx = texels[0], ny = texels[1];
  const int ox = nx / factor, oy = ny / factor, oz = texels[2] / factor;
  std::vector<std::uint8_t> out(std::size_t(ox) * std::size_t(oy) * std::size_t(oz) * 4);
  const float count = float(factor) * float(factor) * float(factor);
  for (int z = 0; z < oz; ++z)
    for (int y = 0; y < oy; ++y)
      for (int x = 0; x < ox; ++x) {
        unsigned sum[4] = {0, 0, 0, 0};
        for (int dz = 0; dz < factor; ++dz)
          for (int dy = 0; dy < factor; ++dy) {
            const std::uint8_t* row =
                rgba +
                ((std::size_t(z * factor + dz) * std::size_t(ny) + std::size_t(y * factor + dy)) *
                     std::size_t(nx) +
                 std::size_t(x * factor)) *
                    4;
            for (int dx = 0; dx < factor; ++dx)
              for (int c = 0; c < 4; ++c) sum[c] += row[dx * 4 + c];
          }
        float alpha = float(sum[3]) / (count * 255.0f);
        float corrected = corrected_alpha(alpha, factor);
        float ratio = alpha > 0 ? corrected / alpha : 0.0f;
        std::uint8_t* o =
            &out[((std::size_t(z) * std::size_t(oy) + std::size_t(y)) * std::size_t(ox) +
                  std::size_t(x)) *
                 4];
        for (int c = 0; c < 3; ++c) o[c] = to_byte(float(sum[c]) / (count * 255.0f) * ratio);
        o[3] = to_byte(corrected);
      }
  return out;
}

}  // namespace tessera::scenegraph
