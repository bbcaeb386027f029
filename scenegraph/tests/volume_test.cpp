#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

#include "volume.h"

namespace vr = tessera::volren;

TEST(VolrenField, BlocksComputeTheSameBitsAsSingleVoxels) {
  vr::Field f;
  for (vr::Dims origin :
       {vr::Dims{0, 0, 0}, vr::Dims{64, 192, 128}, vr::Dims{576, 16, 240}, vr::Dims{3, 7, 11}}) {
    vr::Dims size{16, 12, 8};
    std::vector<float> block(16 * 12 * 8);
    f.fill(origin, size, block.data());
    std::size_t i = 0;
    for (int z = 0; z < size[2]; ++z)
      for (int y = 0; y < size[1]; ++y)
        for (int x = 0; x < size[0]; ++x, ++i) {
          float want = f.value(origin[0] + x, origin[1] + y, origin[2] + z);
          ASSERT_EQ(std::memcmp(&block[i], &want, sizeof want), 0)
              << "voxel " << origin[0] + x << "," << origin[1] + y << "," << origin[2] + z;
        }
  }
}

TEST(VolrenField, TheDecompositionDoesNotChangeTheField) {
  // The whole 64x32x32 volume in one piece equals it assembled from 16^3 blocks.
  vr::Field f;
  std::vector<float> whole(64 * 32 * 32), part(16 * 16 * 16);
  f.fill({0, 0, 0}, {64, 32, 32}, whole.data());
  for (int bz = 0; bz < 2; ++bz)
    for (int by = 0; by < 2; ++by)
      for (int bx = 0; bx < 4; ++bx) {
        f.fill({bx * 16, by * 16, bz * 16}, {16, 16, 16}, part.data());
        for (int z = 0; z < 16; ++z)
          for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x)
              ASSERT_EQ(part[std::size_t((z * 16 + y) * 16 + x)],
                        whole[std::size_t(((bz * 16 + z) * 32 + by * 16 + y) * 64 + bx * 16 + x)]);
      }
}

TEST(VolrenField, DeterministicPerSeedAndNotFlat) {
  vr::Field a(2003), b(2003), c(2004);
  std::vector<float> va(32 * 32 * 32), vb(va.size()), vc(va.size());
  a.fill({100, 50, 20}, {32, 32, 32}, va.data());
  b.fill({100, 50, 20}, {32, 32, 32}, vb.data());
  c.fill({100, 50, 20}, {32, 32, 32}, vc.data());
  EXPECT_EQ(va, vb);
  EXPECT_NE(va, vc);
  double sum = 0, sum2 = 0;
  for (float v : va) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 1.0f);
    sum += v;
    sum2 += double(v) * v;
  }
  double mean = sum / double(va.size());
  EXPECT_GT(std::sqrt(sum2 / double(va.size()) - mean * mean), 0.05);
}

TEST(VolrenBlocks, DefaultLayoutIsThePapers) {
  vr::BlockLayout l({640, 256, 256}, 64, 6);
  EXPECT_EQ(l.grid(), (vr::Dims{10, 4, 4}));
  ASSERT_EQ(l.blocks().size(), 160u);
  const vr::Block& b = l.blocks()[37];  // x fastest: 37 = 7 + 10 * 3
  EXPECT_EQ(b.origin, (vr::Dims{448, 192, 0}));
  EXPECT_EQ(b.owner, 37 % 6);
  EXPECT_EQ(b.bounds.min.x, 448);
  EXPECT_EQ(b.bounds.max.y, 256);
  EXPECT_EQ(b.bounds.max.z, 64);
  EXPECT_EQ(l.blocks()[159].origin, (vr::Dims{576, 192, 192}));
}

TEST(VolrenBlocks, RoundRobinOwnershipCoversEveryBlockOnce) {
  for (int ranks : {1, 2, 3, 7, 160, 200}) {
    vr::BlockLayout l({640, 256, 256}, 64, ranks);
    std::set<int> seen;
    for (int r = 0; r < ranks; ++r)
      for (int i : l.owned_by(r)) {
        EXPECT_EQ(i % ranks, r);
        EXPECT_TRUE(seen.insert(i).second);
      }
    EXPECT_EQ(seen.size(), 160u);
  }
}

TEST(VolrenBlocks, DimsNotAMultipleOfTheBlockAreAnError) {
  try {
    vr::BlockLayout({65, 32, 32}, 16, 1);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("X = 65 is not a multiple of the block size 16"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(vr::BlockLayout({64, 32, 30}, 16, 1), std::runtime_error);
}

TEST(VolrenBlocks, ParseDims) {
  EXPECT_EQ(vr::parse_dims("640,256,256"), (vr::Dims{640, 256, 256}));
  for (const char* bad : {"", "64,32", "64,32,32,1", "64,x,32", "0,32,32", "64,,32", "-4,2,2"})
    EXPECT_THROW(vr::parse_dims(bad), std::runtime_error) << bad;
}

TEST(VolrenTransferFunction, PremultipliedAndRisingOpacity) {
  vr::TransferFunction tf;
  EXPECT_EQ(tf(0.0f)[3], 0);
  EXPECT_GT(tf(1.0f)[3], 0);
  int prev = 0;
  for (int i = 0; i <= 100; ++i) {
    auto c = tf(float(i) / 100);
    EXPECT_GE(c[3], prev);
    prev = c[3];
    for (int k = 0; k < 3; ++k) EXPECT_LE(c[std::size_t(k)], c[3]);
  }
}
