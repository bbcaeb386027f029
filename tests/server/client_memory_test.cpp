// The memory cap's rules against a chain that stands in for GL: it answers the binding
// queries from what the test bound, keeps GL's error flag, and counts the allocating calls
// that reach it.

// gtest first: the X11 headers the SPU interface brings in define None, which gtest uses.
#include <gtest/gtest.h>
// (keeps the order)
#include "client_memory.h"

#include <map>

#include "tessera/dispatch/tables.h"

namespace tessera::server {
namespace {

constexpr GLenum kTex2D = 0x0DE1, kTexBinding2D = 0x8069, kCubeMap = 0x8513;
constexpr GLenum kCubeBinding = 0x8514, kArrayBuffer = 0x8892, kArrayBinding = 0x8894;
constexpr GLenum kRGBA8 = 0x8058, kRGBA32F = 0x8814, kOutOfMemory = 0x0505;
constexpr GLenum kInvalidEnum = 0x0500;
constexpr std::uint64_t kMiB = 1 << 20;

struct FakeGL {
  DispatchTable table{};
  std::map<GLenum, GLint> bound;  // binding query -> name
  GLenum error = 0;               // GL's error flag
  int allocations = 0;
  FakeGL() {
    fill_zero(table);
    table.glGetIntegerv = {[](void* s, GLenum pname, GLint* v) {
                             auto* g = static_cast<FakeGL*>(s);
                             auto it = g->bound.find(pname);
                             if (it == g->bound.end()) {
                               if (!g->error) g->error = kInvalidEnum;
                               return;
                             }
                             *v = it->second;
                           },
                           this};
    table.glGetError = {[](void* s) -> GLenum {
                          auto* g = static_cast<FakeGL*>(s);
                          GLenum e = g->error;
                          g->error = 0;
                          return e;
                        },
                        this};
    table.glTexImage2D = {[](void* s, GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum,
                             const void*) { ++static_cast<FakeGL*>(s)->allocations; },
                          this};
    table.glTexStorage2D = {[](void* s, GLenum, GLsizei, GLenum, GLsizei, GLsizei) {
                              ++static_cast<FakeGL*>(s)->allocations;
                            },
                            this};
    table.glBufferData = {[](void* s, GLenum, GLsizeiptr, const void*, GLenum) {
                            ++static_cast<FakeGL*>(s)->allocations;
                          },
                          this};
  }
};

class ClientMemoryTest : public ::testing::Test {
 protected:
  FakeGL gl;
  unpacker::StreamErrors errors;
  ClientMemory memory{8 * kMiB, gl.table, &errors, "test client"};
  DispatchTable t{};

  void SetUp() override {
    t = gl.table;
    memory.install(t);
    memory.context_created(1, 0);
    memory.made_current(1);
    gl.bound[kTexBinding2D] = 5;
    gl.bound[kCubeBinding] = 6;
    gl.bound[kArrayBinding] = 7;
  }
  // 1 MiB of RGBA8 at a level of the bound 2D texture.
  void mib_image(GLint level = 0) {
    t.glTexImage2D(kTex2D, level, kRGBA8, 512, 512, 0, 0x1908, 0x1401, nullptr);
  }
  bool out_of_memory() {
    bool oom = !errors.pending.empty() && errors.pending.front() == kOutOfMemory;
    errors.pending.clear();
    return oom;
  }
};

TEST_F(ClientMemoryTest, ImagesAreChargedToTheirLevelAndRespecifyingReplacesTheCharge) {
  mib_image(0);
  mib_image(0);  // the same level again: still 1 MiB
  EXPECT_EQ(memory.used(), kMiB);
  mib_image(1);
  EXPECT_EQ(memory.used(), 2 * kMiB);
  EXPECT_EQ(gl.allocations, 3);
  EXPECT_TRUE(errors.pending.empty());
}

TEST_F(ClientMemoryTest, ACallPastTheCapIsOutOfMemoryAndNeverReachesGL) {
  t.glTexImage2D(kTex2D, 0, kRGBA32F, 1024, 1024, 0, 0x1908, 0x1406, nullptr);  // 16 MiB
  EXPECT_TRUE(out_of_memory());
  EXPECT_EQ(gl.allocations, 0);
  EXPECT_EQ(memory.used(), 0u);
  // Extents that would wrap a 64-bit product read as too big, not as small.
  t.glTexImage2D(kTex2D, 0, kRGBA32F, 0x7FFFFFFF, 0x7FFFFFFF, 0, 0x1908, 0x1406, nullptr);
  t.glBufferData(kArrayBuffer, GLsizeiptr(1) << 62, nullptr, 0x88E4);
  EXPECT_TRUE(out_of_memory());
  EXPECT_EQ(gl.allocations, 0);
  // What fits still goes through.
  t.glBufferData(kArrayBuffer, GLsizeiptr(kMiB), nullptr, 0x88E4);
  EXPECT_EQ(gl.allocations, 1);
  EXPECT_EQ(memory.used(), kMiB);
}

TEST_F(ClientMemoryTest, ASizePastGLsOwnLimitIsLeftToGL) {
  // GL_INVALID_VALUE is the program's error for a width past GL_MAX_TEXTURE_SIZE, and GL
  // allocates nothing for it: the cap lets GL say so (piglit's teximage-errors).
  gl.bound[0x0D33] = 16384;
  t.glTexImage2D(kTex2D, 0, kRGBA32F, 32768, 1024, 0, 0x1908, 0x1406, nullptr);  // 512 MiB
  EXPECT_FALSE(out_of_memory());
  EXPECT_EQ(gl.allocations, 1);
  t.glTexImage2D(kTex2D, 0, kRGBA32F, 16384, 16384, 0, 0x1908, 0x1406, nullptr);  // 4 GiB
  EXPECT_TRUE(out_of_memory());
  EXPECT_EQ(gl.allocations, 1);
}

TEST_F(ClientMemoryTest, DeletingAnObjectGivesItsMemoryBack) {
  for (GLint name = 10; name < 18; ++name) {
    gl.bound[kTexBinding2D] = name;
    mib_image();
  }
  EXPECT_EQ(memory.used(), 8 * kMiB);
  gl.bound[kTexBinding2D] = 18;
  mib_image();
  EXPECT_TRUE(out_of_memory());
  const GLuint gone[] = {10, 11, 99};
  t.glDeleteTextures(3, gone);
  EXPECT_EQ(memory.used(), 6 * kMiB);
  mib_image();
  EXPECT_FALSE(out_of_memory());
  EXPECT_EQ(memory.used(), 7 * kMiB);
}

TEST_F(ClientMemoryTest, ImmutableStorageCountsEveryLevelAndFace) {
  // 256x256 RGBA8: 256 KiB + 64 + 16 + 4 + 1 KiB + ..., six faces of it.
  t.glTexStorage2D(kCubeMap, 9, kRGBA8, 256, 256);
  std::uint64_t level_sum = 0;
  for (std::uint64_t s = 256; s >= 1; s /= 2) level_sum += s * s * 4;
  EXPECT_EQ(memory.used(), level_sum * 6);
  t.glTexStorage2D(kCubeMap, 1, kRGBA8, 4096, 4096);  // 6 x 64 MiB
  EXPECT_TRUE(out_of_memory());
  EXPECT_EQ(memory.used(), level_sum * 6);
}

TEST_F(ClientMemoryTest, AShareGroupsMemoryIsGivenBackWithItsLastContext) {
  memory.context_created(2, 1);  // shares with 1
  mib_image();
  memory.made_current(2);
  gl.bound[kTexBinding2D] = 9;
  mib_image();
  EXPECT_EQ(memory.used(), 2 * kMiB);
  memory.context_destroyed(1);
  EXPECT_EQ(memory.used(), 2 * kMiB);  // context 2 still has the group's textures
  memory.context_destroyed(2);
  EXPECT_EQ(memory.used(), 0u);
}

TEST_F(ClientMemoryTest, TheProgramsOwnErrorSurvivesTheQueriesAndABadTargetIsNotCharged) {
  gl.error = 0x0502;  // the program's GL_INVALID_OPERATION, not yet asked for
  mib_image();
  ASSERT_EQ(errors.pending.size(), 1u);
  EXPECT_EQ(errors.pending.front(), 0x0502u);
  errors.pending.clear();
  // A target whose binding the context does not have: GL's error, nothing charged.
  gl.bound.erase(kTexBinding2D);
  mib_image(1);
  EXPECT_EQ(memory.used(), kMiB);
  EXPECT_TRUE(errors.pending.empty());
  // Without a current context nothing is charged or refused.
  memory.made_current(0);
  t.glBufferData(kArrayBuffer, GLsizeiptr(1) << 40, nullptr, 0x88E4);
  EXPECT_FALSE(out_of_memory());
}

TEST_F(ClientMemoryTest, NothingIsChargedBetweenBeginAndEndOrInACompiledList) {
  memory.set_passing(true);
  t.glTexImage2D(kTex2D, 0, kRGBA32F, 1024, 1024, 0, 0x1908, 0x1406, nullptr);
  EXPECT_EQ(gl.allocations, 1);
  EXPECT_EQ(memory.used(), 0u);
  memory.set_passing(false);
}

TEST(ClientMemoryTexels, FormatsTakeWhatMesaStores) {
  EXPECT_EQ(ClientMemory::texel_bytes(0x8229), 1u);   // R8
  EXPECT_EQ(ClientMemory::texel_bytes(0x81A5), 2u);   // DEPTH_COMPONENT16
  EXPECT_EQ(ClientMemory::texel_bytes(0x1907), 4u);   // RGB, unsized
  EXPECT_EQ(ClientMemory::texel_bytes(0x881A), 8u);   // RGBA16F
  EXPECT_EQ(ClientMemory::texel_bytes(0x8815), 16u);  // RGB32F, padded
}

}  // namespace
}  // namespace tessera::server
