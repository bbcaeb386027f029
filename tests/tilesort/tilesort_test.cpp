#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "bounds.h"
#include "frag_coord.h"
#include "known_state.h"
#include "level_formats.h"
#include "strip.h"
#include "tessera/dispatch/command_info.h"
#include "tiles.h"

namespace tessera::tilesort {
namespace {

Layout parse(const std::string& tiles, int servers) {
  Layout l;
  std::string error;
  EXPECT_TRUE(l.parse(tiles, "", servers, &error)) << error;
  return l;
}

TEST(BarrierCount, ScalesByTheTilesOfTheSameServer) {
  // Server 0 shows the top-left and the bottom-right tile: two connections there.
  Layout l = parse("0:0,0,128,128/1:128,0,128,128/2:0,128,128,128/0:128,128,128,128", 3);
  EXPECT_EQ(l.barrier_count(0, 3), 6u);
  EXPECT_EQ(l.barrier_count(1, 3), 3u);
  EXPECT_EQ(l.barrier_count(2, 3), 3u);
  EXPECT_EQ(l.barrier_count(3, 3), 6u);
  // 0 means every client connected: it stays so.
  EXPECT_EQ(l.barrier_count(0, 0), 0u);
  EXPECT_EQ(l.barrier_count(3, 0), 0u);
}

TEST(BarrierCount, GridOnFewerServers) {
  // grid:3x2 on two servers: tiles go to servers 0, 1, 0, 1, 0, 1.
  Layout l = parse("grid:3x2", 2);
  l.fit(300, 200);
  ASSERT_EQ(l.tile_count(), 6u);
  for (std::size_t t = 0; t < 6; ++t) EXPECT_EQ(l.barrier_count(t, 2), 6u) << t;
  Layout one = parse("0:0,0,64,64", 1);
  EXPECT_EQ(one.barrier_count(0, 5), 5u);
}

TEST(BarrierCount, SaturatesInsteadOfWrapping) {
  Layout l = parse("0:0,0,10,10/0:10,0,10,10", 1);
  EXPECT_EQ(l.barrier_count(0, 0xffffffffu), 0xffffffffu);
}

constexpr GLenum kDepthTest = 0x0B71, kBlend = 0x0BE2, kDither = 0x0BD0, kLighting = 0x0B50,
                 kLight1 = 0x4001, kTexture2D = 0x0DE1, kTexGenS = 0x0C60, kScissor = 0x0C11;
constexpr GLbitfield kEnableBit = 0x2000, kColorBit = 0x4000, kLightingBit = 0x40,
                     kTextureBit = 0x40000, kCurrentBit = 0x1, kClientVertexArrayBit = 0x2;

TEST(KnownState, StartsAtGLsDefaults) {
  KnownState k;
  EXPECT_EQ(k.enabled(kDepthTest, 0), false);
  EXPECT_EQ(k.enabled(kDither, 0), true);
  EXPECT_EQ(k.enabled(0x809D, 0), true);  // GL_MULTISAMPLE
  EXPECT_EQ(k.enabled(kTexture2D, 3), false);
  EXPECT_EQ(k.client_enabled(0x8074), false);  // GL_VERTEX_ARRAY
  float v[4];
  int n = 0;
  ASSERT_TRUE(k.current(0x0B00, 0, v, &n));
  EXPECT_EQ(n, 4);
  EXPECT_EQ(v[0], 1.0f);
  ASSERT_TRUE(k.current(0x0B02, 0, v, &n));
  EXPECT_EQ(n, 3);
  EXPECT_EQ(v[2], 1.0f);
  ASSERT_TRUE(k.current(0x0B03, 5, v, &n));
  EXPECT_EQ(v[3], 1.0f);
  // Caps that are not followed are never answered.
  EXPECT_FALSE(KnownState::followed(0x8DB9));  // GL_FRAMEBUFFER_SRGB
  EXPECT_EQ(k.enabled(0x8DB9, 0), std::nullopt);
}

TEST(KnownState, PerUnitCapsFollowTheUnit) {
  KnownState k;
  k.enable(kTexture2D, true, 1);
  EXPECT_EQ(k.enabled(kTexture2D, 0), false);
  EXPECT_EQ(k.enabled(kTexture2D, 1), true);
  // A unit beyond those followed: no unit's value is kept.
  k.enable(kTexture2D, true, 9);
  EXPECT_EQ(k.enabled(kTexture2D, 1), std::nullopt);
  EXPECT_EQ(k.enabled(kTexture2D, 0), std::nullopt);
  EXPECT_EQ(k.enabled(kTexGenS, 0), false);
}

TEST(KnownState, RestoreTakesOnlyTheSavedGroups) {
  KnownState k;
  k.enable(kBlend, true, 0);
  k.enable(kLight1, true, 0);
  KnownState saved = k;
  k.enable(kBlend, false, 0);
  k.enable(kLight1, false, 0);
  k.enable(kDepthTest, true, 0);
  // GL_COLOR_BUFFER_BIT saves GL_BLEND, not GL_LIGHT1 or GL_DEPTH_TEST.
  KnownState c = k;
  c.restore(saved, kColorBit);
  EXPECT_EQ(c.enabled(kBlend, 0), true);
  EXPECT_EQ(c.enabled(kLight1, 0), false);
  EXPECT_EQ(c.enabled(kDepthTest, 0), true);
  KnownState l = k;
  l.restore(saved, kLightingBit);
  EXPECT_EQ(l.enabled(kLight1, 0), true);
  EXPECT_EQ(l.enabled(kBlend, 0), false);
  KnownState e = k;
  e.restore(saved, kEnableBit);
  EXPECT_EQ(e.enabled(kBlend, 0), true);
  EXPECT_EQ(e.enabled(kLight1, 0), true);
  EXPECT_EQ(e.enabled(kDepthTest, 0), false);
}

TEST(KnownState, TextureBitRestoresEveryUnit) {
  KnownState k;
  k.enable(kTexture2D, true, 1);
  KnownState saved = k;
  k.enable(kTexture2D, false, 1);
  k.enable(kTexGenS, true, 0);
  k.restore(saved, kTextureBit);
  EXPECT_EQ(k.enabled(kTexture2D, 1), true);
  EXPECT_EQ(k.enabled(kTexGenS, 0), false);
}

TEST(KnownState, CurrentValuesAndTheirStack) {
  KnownState k;
  const float red[4] = {1, 0, 0, 0.5f};
  k.set_color(red);
  const float tc[4] = {0.5f, 0.25f, 0, 1};
  k.set_texcoord(1, tc);
  KnownState saved = k;
  k.forget_current();
  float v[4];
  int n = 0;
  EXPECT_FALSE(k.current(0x0B00, 0, v, &n));
  EXPECT_FALSE(k.current(0x0B03, 1, v, &n));
  KnownState not_current = k;
  not_current.restore(saved, kEnableBit);
  EXPECT_FALSE(not_current.current(0x0B00, 0, v, &n));
  k.restore(saved, kCurrentBit);
  ASSERT_TRUE(k.current(0x0B00, 0, v, &n));
  EXPECT_EQ(v[3], 0.5f);
  ASSERT_TRUE(k.current(0x0B03, 1, v, &n));
  EXPECT_EQ(v[1], 0.25f);
  // A unit not followed forgets every unit's coordinates.
  k.set_texcoord(12, tc);
  EXPECT_FALSE(k.current(0x0B03, 0, v, &n));
}

TEST(KnownState, ClientArraysPerClientUnit) {
  constexpr GLenum kTexCoordArray = 0x8078, kColorArray = 0x8076;
  KnownState k;
  k.set_client_active(1);
  k.client_enable(kTexCoordArray, true);
  k.client_enable(kColorArray, true);
  EXPECT_EQ(k.client_enabled(kTexCoordArray), true);
  KnownState saved = k;
  k.set_client_active(0);
  EXPECT_EQ(k.client_enabled(kTexCoordArray), false);
  k.client_enable(kColorArray, false);
  k.restore_client(saved, kClientVertexArrayBit);
  EXPECT_EQ(k.client_active(), 1u);
  EXPECT_EQ(k.client_enabled(kColorArray), true);
  k.forget_client();
  EXPECT_EQ(k.client_enabled(kColorArray), std::nullopt);
  EXPECT_EQ(k.enabled(kScissor, 0), false);  // server-side caps are apart
  k.forget_enables();
  EXPECT_EQ(k.enabled(kScissor, 0), std::nullopt);
  EXPECT_EQ(k.enabled(kLighting, 0), std::nullopt);
}

constexpr std::uint32_t kTex2D = 0x0DE1, kCubeMap = 0x8513, kCubeNegZ = 0x851A, kRGBA = 0x1908,
                        kRGBA8 = 0x8058, kDepth = 0x1902, kDepth16 = 0x81A5, kDepth24S8 = 0x88F0,
                        kDepthStencil = 0x84F9, kStencil = 0x1901, kInvalidOp = 0x0502;

TEST(LevelFormats, DepthAndColourMustAgree) {
  EXPECT_EQ(LevelFormats::image_error(kRGBA8, kDepth), kInvalidOp);
  EXPECT_EQ(LevelFormats::image_error(kRGBA8, kDepthStencil), kInvalidOp);
  EXPECT_EQ(LevelFormats::image_error(kRGBA8, kStencil), kInvalidOp);
  EXPECT_EQ(LevelFormats::image_error(kDepth16, kRGBA), kInvalidOp);
  EXPECT_EQ(LevelFormats::image_error(kDepth24S8, kStencil), kInvalidOp);
  EXPECT_EQ(LevelFormats::image_error(kRGBA8, kRGBA), 0u);
  EXPECT_EQ(LevelFormats::image_error(3, 0x1900), 0u);  // colour index data: remapped
  EXPECT_EQ(LevelFormats::image_error(kDepth16, kDepthStencil), 0u);
  EXPECT_EQ(LevelFormats::image_error(kDepth24S8, kDepth), 0u);
}

TEST(LevelFormats, WhatCannotBeToldIsNotJudged) {
  EXPECT_EQ(LevelFormats::image_error(0x1234, kDepth), 0u);    // no format: another error
  EXPECT_EQ(LevelFormats::image_error(kDepth16, 0x1234), 0u);  // GL_INVALID_ENUM first
  EXPECT_EQ(LevelFormats::image_error(0x8D48, kRGBA), 0u);     // stencil-only: rules of its own
  EXPECT_EQ(LevelFormats::image_error(0x83F0, kDepth), 0u);    // compressed
}

TEST(LevelFormats, SubImagesFollowTheLevelsDefinitionsAndForgetting) {
  LevelFormats f;
  EXPECT_EQ(f.sub_image_error(5, kTex2D, 0, kDepth), 0u);  // never defined here
  f.define(5, kTex2D, 0, kRGBA8);
  EXPECT_EQ(f.sub_image_error(5, kTex2D, 0, kDepth), kInvalidOp);
  EXPECT_EQ(f.sub_image_error(5, kTex2D, 1, kDepth), 0u);
  EXPECT_EQ(f.sub_image_error(5, kTex2D, 0, kRGBA), 0u);
  f.storage(6, kCubeMap, 2, kDepth16);
  EXPECT_EQ(f.sub_image_error(6, kCubeNegZ, 1, kRGBA), kInvalidOp);
  EXPECT_EQ(f.sub_image_error(6, kCubeNegZ, 2, kRGBA), 0u);
  EXPECT_EQ(f.internal_format(6, kCubeNegZ, 0), kDepth16);
  f.forget(6);
  EXPECT_EQ(f.sub_image_error(6, kCubeNegZ, 1, kRGBA), 0u);
  EXPECT_EQ(f.sub_image_error(5, kTex2D, 0, kDepth), kInvalidOp);  // others stay
  f.storage(5, kTex2D, 1, kDepth16);                               // storage replaces
  EXPECT_EQ(f.sub_image_error(5, kTex2D, 0, kRGBA), kInvalidOp);
  f.forget_all();
  EXPECT_EQ(f.internal_format(5, kTex2D, 0), 0u);
}

TEST(FragCoord, UsesBecomeTheProgramsWindowCoordinatesAfterTheDirectives) {
  std::string out;
  const std::string src =
      "#version 120\n#extension GL_ARB_foo : enable\n"
      "void main() { gl_FragColor = vec4(gl_FragCoord.x / 8.0, gl_FragCoord.y, 0, 1); }\n";
  ASSERT_TRUE(rewrite_frag_coord(src, &out));
  const std::string use =
      "vec4((gl_FragCoord.xy + tessera_FragCoordOffset.xy) * tessera_FragCoordOffset.zw, "
      "gl_FragCoord.zw)";
  EXPECT_EQ(out,
            "#version 120\n#extension GL_ARB_foo : enable\n"
            "uniform vec4 tessera_FragCoordOffset;\n"
            "void main() { gl_FragColor = vec4(" +
                use + ".x / 8.0, " + use + ".y, 0, 1); }\n");
}

TEST(FragCoord, ShadersWithoutItOrThatRedeclareItAreLeftAlone) {
  std::string out = "unchanged";
  EXPECT_FALSE(rewrite_frag_coord("void main() { gl_FragColor = vec4(1); }", &out));
  EXPECT_FALSE(rewrite_frag_coord("// gl_FragCoord in a comment\nvoid main() {}", &out));
  EXPECT_FALSE(rewrite_frag_coord("void main() { float my_gl_FragCoordX = 1.0; }", &out));
  EXPECT_FALSE(
      rewrite_frag_coord("#version 150\nlayout(origin_upper_left) in vec4 gl_FragCoord;\n"
                         "out vec4 c; void main() { c = gl_FragCoord; }",
                         &out));
  EXPECT_EQ(out, "unchanged");
  ASSERT_TRUE(
      rewrite_frag_coord("#version 300 es\nout vec4 c; void main() { c = gl_FragCoord; }", &out));
  EXPECT_NE(out.find("\nuniform highp vec4 tessera_FragCoordOffset;\n"), std::string::npos);
  // GLSL ES 1.00 says nothing of ES in its source: the context does.
  ASSERT_TRUE(rewrite_frag_coord(
      "precision mediump float;\nvoid main() { gl_FragColor = gl_FragCoord; }", &out, true));
  EXPECT_NE(out.find("uniform highp vec4 tessera_FragCoordOffset;"), std::string::npos) << out;
  // No #version: the declaration goes first.
  ASSERT_TRUE(rewrite_frag_coord("void main() { gl_FragColor = gl_FragCoord; }", &out));
  EXPECT_EQ(out.rfind("uniform vec4 tessera_FragCoordOffset;\n", 0), 0u);
}

TEST(MatrixState, ForgottenTopsStayUnknownUntilLoadedAndTheModeUntilSet) {
  constexpr unsigned kModelview = 0x1700, kProjection = 0x1701;
  MatrixState m;
  m.push();  // a known entry below the top
  m.forget();
  EXPECT_FALSE(m.known());
  EXPECT_FALSE(m.mode_known());
  // Which stack a load goes to is not known while the mode is not.
  m.load(MatrixState::translate(1, 2, 3));
  EXPECT_FALSE(m.known(MatrixState::kModelview));
  m.mode(kModelview);
  EXPECT_TRUE(m.mode_known());
  m.mult(MatrixState::scale(2, 2, 2));
  EXPECT_FALSE(m.known(MatrixState::kModelview));
  m.load(MatrixState::translate(1, 2, 3));
  EXPECT_TRUE(m.known(MatrixState::kModelview));
  EXPECT_FALSE(m.known());  // the projection is still unknown
  m.mode(kProjection);
  m.load(MatrixState::ortho(0, 1, 0, 1, -1, 1));
  EXPECT_TRUE(m.known());
  m.mode(kModelview);
  m.push();
  m.forget();
  m.mode(kModelview);
  m.pop();  // back to the entry pushed before the forgetting: known again
  EXPECT_TRUE(m.known(MatrixState::kModelview));
  EXPECT_EQ(m.modelview()[12], 1.0);
}

// Commands as the packer encodes them: opcode, length, operands (here only 4-byte ones).
std::vector<std::byte> encoded(const std::vector<std::pair<const char*, int>>& commands) {
  std::vector<std::byte> out;
  for (auto [name, operands] : commands) {
    std::uint32_t head[2] = {kCommands[find_command(name)].opcode, std::uint32_t(8 + 4 * operands)};
    std::size_t at = out.size();
    out.resize(at + head[1]);
    std::memcpy(out.data() + at, head, 8);
  }
  return out;
}

TEST(Stripper, FindsWhatGLRefusesInsideAPrimitive) {
  Stripper s;
  EXPECT_FALSE(s.refused_inside_begin(encoded({{"glBegin", 1},
                                               {"glColor4f", 4},
                                               {"glVertex3f", 3},
                                               {"glMaterialf", 3},
                                               {"glCallList", 1},
                                               {"glCallLists", 3},
                                               {"glArrayElement", 1},
                                               {"glEnd", 0}})));
  EXPECT_FALSE(s.refused_inside_begin(
      encoded({{"glAlphaFunc", 2}, {"glBegin", 1}, {"glEnd", 0}, {"glClear", 1}})));
  EXPECT_TRUE(s.refused_inside_begin(
      encoded({{"glBegin", 1}, {"glVertex3f", 3}, {"glAlphaFunc", 2}, {"glEnd", 0}})));
  EXPECT_TRUE(s.refused_inside_begin(encoded({{"glBegin", 1}, {"glBegin", 1}, {"glEnd", 0}})));
  EXPECT_TRUE(s.refused_inside_begin(encoded({{"glBegin", 1}, {"glDrawArrays", 3}, {"glEnd", 0}})));
}

}  // namespace
}  // namespace tessera::tilesort
