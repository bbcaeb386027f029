// The octmesh: OpenRM's volume primitive, an RGBA8 3D texture drawn as textured slices,
// back to front for the current view (Cabral et al. 1994). The slices are axis-aligned:
// perpendicular to the axis along which the eye is farthest from the mesh's centre, one per
// texel layer along it, through the texel centres. The texture holds premultiplied colour,
// to be blended with glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA) (the renderer's
// transparent pass sets that).
#pragma once

#include <GL/gl.h>

#include <array>
#include <cstdint>
#include <vector>

#include "tessera/scenegraph/math.h"

namespace tessera::scenegraph {

struct Slice {
  std::array<Vec3, 4> vertex;    // in the octmesh's coordinates, counter-clockwise
  std::array<Vec3, 4> texcoord;  // texture coordinates in [0, 1]
};

// The slices of a texture of `texels` texels per axis filling `extent`, seen from `eye`
// (in the same coordinates), back to front. Pure: the same arguments give bit-identical
// slices on every rank.
std::vector<Slice> octmesh_slices(const std::array<int, 3>& texels, const Box& extent,
                                  const Vec3& eye);

class Octmesh {
 public:
  // Uploads `rgba` (premultiplied RGBA8, x fastest, texels[0]*texels[1]*texels[2]*4 bytes)
  // as one GL_TEXTURE_3D with glTexImage3D; the GL context must be current. Throws
  // std::runtime_error if the GL has no glTexImage3D or the upload fails.
  Octmesh(const std::array<int, 3>& texels, const std::uint8_t* rgba, const Box& extent);
  ~Octmesh();
  Octmesh(const Octmesh&) = delete;
  Octmesh& operator=(const Octmesh&) = delete;

  // Draws the slices for an eye at `eye` (the mesh's coordinates) in immediate mode.
  void draw(const Vec3& eye) const;

  const std::array<int, 3>& texels() const { return texels_; }
  const Box& extent() const { return extent_; }
  std::size_t texture_bytes() const {
    return std::size_t(texels_[0]) * std::size_t(texels_[1]) * std::size_t(texels_[2]) * 4;
  }

 private:
  std::array<int, 3> texels_;
  Box extent_;
  GLuint texture_ = 0;
};

// Opacity correction for slices `factor` times farther apart (Laur and Hanrahan 1991): one
// slice must absorb what `factor` slices of opacity alpha absorbed, 1 - (1 - alpha)^factor.
float corrected_alpha(float alpha, int factor);

// A level-of-detail texture: each axis divided by `factor` (which must divide every size),
// each texel the mean of its factor^3 premultiplied texels, with the opacity corrected for
// `factor` times fewer slices and the colour scaled by the same ratio (so the
// unpremultiplied colour stays). Throws std::runtime_error for a factor that does not
// divide the sizes.
std::vector<std::uint8_t> downsample_premultiplied(const std::array<int, 3>& texels,
                                                   const std::uint8_t* rgba, int factor);

}  // namespace tessera::scenegraph
