// The data side of tessera-volren: the synthetic field, its block decomposition, and the
// transfer function that turns a block into an RGBA8 texture. No GL here, so all of it is
// unit-tested directly.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tessera/scenegraph/math.h"

namespace tessera::volren {

using Dims = std::array<int, 3>;

// "X,Y,Z" (each 1 or more). Throws std::runtime_error naming the bad text.
Dims parse_dims(const std::string& text);

// A turbulence-like scalar field on the integer grid: the sum of `octaves` octaves of
// value noise (an integer hash per lattice point, smoothstep-weighted trilinear
// interpolation), |noise| per octave as in Perlin's turbulence, halving lattice spacing
// and amplitude per octave, normalised to [0, 1]. A pure function of (x, y, z) and the
// seed: every rank, block and run computes the same bits for a voxel.
class Field {
 public:
  explicit Field(std::uint32_t seed = 2003, int octaves = 5, int base_spacing = 64);

  // One voxel; the reference for fill().
  float value(int x, int y, int z) const;
  // The voxels of the box at `origin` of `size` (x fastest) into out (size product floats).
  // Bit-identical to value() per voxel, and fast: lattice values and interpolation
  // weights are shared along each axis.
  void fill(const Dims& origin, const Dims& size, float* out) const;

 private:
  float lattice(int octave, int x, int y, int z) const;
  std::uint32_t seed_;
  int octaves_;
  std::vector<int> spacing_;
  std::vector<float> amplitude_;
  float scale_;
};

struct Block {
  int index = 0;
  int owner = 0;           // index % ranks (round robin)
  Dims origin{};           // in voxels
  int size = 0;            // voxels per axis
  scenegraph::Box bounds;  // in the volume's voxel coordinates
};

// The volume cut into cubes of `block` voxels, numbered x fastest, owned round robin.
// Throws std::runtime_error if a dimension is not a multiple of the block size.
class BlockLayout {
 public:
  BlockLayout(const Dims& dims, int block, int ranks);
  const Dims& dims() const { return dims_; }
  const Dims& grid() const { return grid_; }  // blocks per axis
  int block_size() const { return block_; }
  const std::vector<Block>& blocks() const { return blocks_; }
  std::vector<int> owned_by(int rank) const;

 private:
  Dims dims_;
  Dims grid_;
  int block_;
  std::vector<Block> blocks_;
};

// Density in [0, 1] to premultiplied RGBA8, through a 256-entry table: transparent below a
// threshold, then rising opacity over a blue - cyan - yellow - red ramp.
class TransferFunction {
 public:
  TransferFunction();
  std::array<std::uint8_t, 4> operator()(float density) const;
  void apply(const float* density, std::size_t n, std::uint8_t* rgba) const;

 private:
  std::array<std::uint8_t, 256 * 4> lut_;
};

}  // namespace tessera::volren
