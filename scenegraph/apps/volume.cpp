#include "volume.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace tessera::volren {

namespace {

std::uint32_t mix(std::uint32_t h) {
  // murmur3's finaliser: every input bit reaches every output bit.
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

float lerp(float a, float b, float w) {
  return a + (b - a) * w;
}

// Where voxel x falls between the lattice points of spacing s: the cell, and the
// smoothstep weight of the voxel's centre inside it.
struct AxisWeight {
  int cell;
  float w;
};
AxisWeight axis_weight(int x, int s) {
  float t = (float(x % s) + 0.5f) / float(s);
  return {x / s, t * t * (3.0f - 2.0f * t)};
}

}  // namespace

Dims parse_dims(const std::string& text) {
  Dims d{};
  std::size_t pos = 0;
  for (int i = 0; i < 3; ++i) {
    std::size_t end = text.find(',', pos);
    if ((i < 2) != (end != std::string::npos))
      throw std::runtime_error("--dims '" + text + "': wants X,Y,Z");
    std::string part = text.substr(pos, end == std::string::npos ? end : end - pos);
    char* stop = nullptr;
    errno = 0;
    long v = std::strtol(part.c_str(), &stop, 10);
    if (part.empty() || *stop != '\0' || errno == ERANGE || v < 1 || v > 65536)
      throw std::runtime_error("--dims '" + text + "': '" + part + "' is not a size (1 to 65536)");
    d[std::size_t(i)] = int(v);
    pos = end + 1;
  }
  return d;
}

Field::Field(std::uint32_t seed, int octaves, int base_spacing) : seed_(seed), octaves_(octaves) {
  if (octaves < 1 || base_spacing < 1)
    throw std::runtime_error("Field: wants at least one octave and a spacing of 1 or more");
  float total = 0;
  for (int o = 0; o < octaves; ++o) {
    spacing_.push_back(std::max(1, base_spacing >> o));
    amplitude_.push_back(std::ldexp(1.0f, -o));
    total += amplitude_.back();
  }
  scale_ = 1.0f / total;
}

float Field::lattice(int octave, int x, int y, int z) const {
  std::uint32_t h = mix(seed_ ^ mix(std::uint32_t(octave) + 0x9e3779b9u));
  h = mix(h ^ std::uint32_t(z));
  h = mix(h ^ std::uint32_t(y) * 0x27d4eb2fu);
  h = mix(h ^ std::uint32_t(x) * 0x165667b1u);
  return float(h >> 8) * (2.0f / 16777216.0f) - 1.0f;
}

float Field::value(int x, int y, int z) const {
  float sum = 0;
  for (int o = 0; o < octaves_; ++o) {
    int s = spacing_[std::size_t(o)];
    AxisWeight ax = axis_weight(x, s), ay = axis_weight(y, s), az = axis_weight(z, s);
    float b[2];
    for (int dx = 0; dx < 2; ++dx) {
      float a[2];
      for (int dy = 0; dy < 2; ++dy)
        a[dy] = lerp(lattice(o, ax.cell + dx, ay.cell + dy, az.cell),
                     lattice(o, ax.cell + dx, ay.cell + dy, az.cell + 1), az.w);
      b[dx] = lerp(a[0], a[1], ay.w);
    }
    sum += amplitude_[std::size_t(o)] * std::abs(lerp(b[0], b[1], ax.w));
  }
  return sum * scale_;
}

void Field::fill(const Dims& origin, const Dims& size, float* out) const {
  const std::size_t n = std::size_t(size[0]) * std::size_t(size[1]) * std::size_t(size[2]);
  for (std::size_t i = 0; i < n; ++i) out[i] = 0;
  std::array<std::vector<AxisWeight>, 3> w;
  std::vector<float> lat, a, b;
  for (int o = 0; o < octaves_; ++o) {
    const int s = spacing_[std::size_t(o)];
    const float amp = amplitude_[std::size_t(o)];
    int l0[3], count[3];
    for (std::size_t k = 0; k < 3; ++k) {
      w[k].resize(std::size_t(size[k]));
      for (int j = 0; j < size[k]; ++j) w[k][std::size_t(j)] = axis_weight(origin[k] + j, s);
      l0[k] = w[k].front().cell;
      count[k] = w[k].back().cell + 2 - l0[k];
    }
    const std::size_t cx = std::size_t(count[0]), cy = std::size_t(count[1]);
    lat.resize(cx * cy * std::size_t(count[2]));
    for (int lz = 0; lz < count[2]; ++lz)
      for (int ly = 0; ly < count[1]; ++ly)
        for (int lx = 0; lx < count[0]; ++lx)
          lat[(std::size_t(lz) * cy + std::size_t(ly)) * cx + std::size_t(lx)] =
              lattice(o, l0[0] + lx, l0[1] + ly, l0[2] + lz);
    a.resize(cx * cy);
    b.resize(cx);
    for (int z = 0; z < size[2]; ++z) {
      const AxisWeight az = w[2][std::size_t(z)];
      const float* p0 = &lat[std::size_t(az.cell - l0[2]) * cx * cy];
      const float* p1 = p0 + cx * cy;
      for (std::size_t i = 0; i < cx * cy; ++i) a[i] = lerp(p0[i], p1[i], az.w);
      for (int y = 0; y < size[1]; ++y) {
        const AxisWeight ay = w[1][std::size_t(y)];
        const float* r0 = &a[std::size_t(ay.cell - l0[1]) * cx];
        const float* r1 = r0 + cx;
        for (std::size_t i = 0; i < cx; ++i) b[i] = lerp(r0[i], r1[i], ay.w);
        float* row =
            out + (std::size_t(z) * std::size_t(size[1]) + std::size_t(y)) * std::size_t(size[0]);
        for (int x = 0; x < size[0]; ++x) {
          const AxisWeight axw = w[0][std::size_t(x)];
          const std::size_t c = std::size_t(axw.cell - l0[0]);
          row[x] += amp * std::abs(lerp(b[c], b[c + 1], axw.w));
        }
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) out[i] = out[i] * scale_;
}

BlockLayout::BlockLayout(const Dims& dims, int block, int ranks) : dims_(dims), block_(block) {
  if (block < 1) throw std::runtime_error("--block " + std::to_string(block) + ": wants 1 or more");
  if (ranks < 1) throw std::runtime_error("BlockLayout: wants 1 or more ranks");
  static const char* kAxis[3] = {"X", "Y", "Z"};
  for (std::size_t k = 0; k < 3; ++k) {
    if (dims[k] < 1 || dims[k] % block != 0)
      throw std::runtime_error("--dims " + std::to_string(dims[0]) + "," + std::to_string(dims[1]) +
                               "," + std::to_string(dims[2]) + ": " + kAxis[k] + " = " +
                               std::to_string(dims[k]) + " is not a multiple of the block size " +
                               std::to_string(block));
    grid_[k] = dims[k] / block;
  }
  for (int bz = 0; bz < grid_[2]; ++bz)
    for (int by = 0; by < grid_[1]; ++by)
      for (int bx = 0; bx < grid_[0]; ++bx) {
        Block b;
        b.index = int(blocks_.size());
        b.owner = b.index % ranks;
        b.origin = {bx * block, by * block, bz * block};
        b.size = block;
        b.bounds.min = {double(b.origin[0]), double(b.origin[1]), double(b.origin[2])};
        b.bounds.max = b.bounds.min + scenegraph::Vec3{double(block), double(block), double(block)};
        blocks_.push_back(b);
      }
}

std::vector<int> BlockLayout::owned_by(int rank) const {
  std::vector<int> out;
  for (const Block& b : blocks_)
    if (b.owner == rank) out.push_back(b.index);
  return out;
}

TransferFunction::TransferFunction() {
  // Colour stops over the visible range, unpremultiplied.
  struct Stop {
    float at, r, g, b;
  };
  static const Stop kRamp[] = {{0.0f, 0.10f, 0.20f, 0.90f},
                               {0.35f, 0.10f, 0.85f, 0.95f},
                               {0.70f, 1.00f, 0.90f, 0.20f},
                               {1.0f, 1.00f, 0.25f, 0.10f}};
  constexpr float kLow = 0.20f, kHigh = 0.65f, kMaxAlpha = 0.22f;
  for (int i = 0; i < 256; ++i) {
    float d = float(i) / 255.0f;
    float t = (d - kLow) / (kHigh - kLow);
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    float alpha = kMaxAlpha * t * t;
    std::size_t k = 0;
    while (k + 2 < std::size(kRamp) && t > kRamp[k + 1].at) ++k;
    float f = (t - kRamp[k].at) / (kRamp[k + 1].at - kRamp[k].at);
    f = f < 0 ? 0 : f > 1 ? 1 : f;
    float rgb[3] = {lerp(kRamp[k].r, kRamp[k + 1].r, f), lerp(kRamp[k].g, kRamp[k + 1].g, f),
                    lerp(kRamp[k].b, kRamp[k + 1].b, f)};
    for (int c = 0; c < 3; ++c)
      lut_[std::size_t(i * 4 + c)] = std::uint8_t(std::lround(rgb[c] * alpha * 255.0f));
    lut_[std::size_t(i * 4 + 3)] = std::uint8_t(std::lround(alpha * 255.0f));
  }
}

std::array<std::uint8_t, 4> TransferFunction::operator()(float density) const {
  std::uint8_t out[4];
  apply(&density, 1, out);
  return {out[0], out[1], out[2], out[3]};
}

void TransferFunction::apply(const float* density, std::size_t n, std::uint8_t* rgba) const {
  for (std::size_t i = 0; i < n; ++i) {
    float d = density[i] * 255.0f + 0.5f;
    int k = d <= 0 ? 0 : d >= 255 ? 255 : int(d);
    for (int c = 0; c < 4; ++c) rgba[i * 4 + std::size_t(c)] = lut_[std::size_t(k * 4 + c)];
  }
}

}  // namespace tessera::volren
