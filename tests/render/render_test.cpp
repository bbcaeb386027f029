// The render SPU in-process: loaded from build/lib/spu like any chain, drawing with Mesa.

#include <gtest/gtest.h>

#include "render_spu.h"
#include "tessera/spu/chain.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <future>
#include <string>
#include <thread>
#include <vector>

namespace {

using tessera::render::kVisualDepth;
using tessera::render::kVisualDouble;
using tessera::render::RenderSpu;

constexpr GLenum kGL_COLOR_BUFFER_BIT = 0x4000, kGL_DEPTH_BUFFER_BIT = 0x0100;
constexpr GLenum kGL_TRIANGLES = 0x0004, kGL_SMOOTH = 0x1D01;
constexpr GLenum kGL_RGBA = 0x1908, kGL_UNSIGNED_BYTE = 0x1401;
constexpr GLenum kGL_FRONT = 0x0404, kGL_BACK = 0x0405;
constexpr GLenum kGL_RENDERER = 0x1F01, kGL_VERSION = 0x1F02;
constexpr GLenum kGL_DRAW_BUFFER = 0x0C01, kGL_DOUBLEBUFFER = 0x0C32, kGL_VIEWPORT = 0x0BA2;
constexpr GLenum kGL_COMPILE = 0x1300, kGL_TEXTURE_2D = 0x0DE1;
constexpr GLenum kGL_FRAMEBUFFER = 0x8D40, kGL_RENDERBUFFER = 0x8D41,
                 kGL_COLOR_ATTACHMENT0 = 0x8CE0, kGL_RGBA8 = 0x8058;
constexpr GLenum kGL_DRAW_FRAMEBUFFER = 0x8CA9, kGL_READ_FRAMEBUFFER = 0x8CA8,
                 kGL_FRAMEBUFFER_BINDING = 0x8CA6, kGL_FRAMEBUFFER_COMPLETE = 0x8CD5;
constexpr GLenum kGL_BACK_LEFT = 0x0402, kGL_DEPTH = 0x1801, kGL_QUADS = 0x0007,
                 kGL_NEAREST = 0x2600, kGL_DEPTH_TEST = 0x0B71;
constexpr GLenum kGL_READ_BUFFER = 0x0C02, kGL_READ_FRAMEBUFFER_BINDING = 0x8CAA,
                 kGL_FRONT_AND_BACK = 0x0408, kGL_LESS = 0x0201;
constexpr GLenum kGL_SAMPLES = 0x80A9, kGL_SCISSOR_TEST = 0x0C11, kGL_DEPTH_COMPONENT = 0x1902,
                 kGL_FLOAT = 0x1406;
constexpr GLenum kGL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE = 0x8CD0, kGL_FRAMEBUFFER_DEFAULT = 0x8218,
                 kGL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE = 0x8216;

class TestHost : public tessera::SpuHost {
 public:
  void enter() override {}
  void leave() override {}
  std::string process_name() const override { return "render_test"; }
};

struct Rgba {
  int r, g, b, a;
};

::testing::AssertionResult near(Rgba got, Rgba want, int tol = 1) {
  if (std::abs(got.r - want.r) <= tol && std::abs(got.g - want.g) <= tol &&
      std::abs(got.b - want.b) <= tol && std::abs(got.a - want.a) <= tol)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "got (" << got.r << ", " << got.g << ", " << got.b << ", " << got.a << "), want ("
         << want.r << ", " << want.g << ", " << want.b << ", " << want.a << ")";
}

class Render : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    // The glx backend needs an X server; ctest's integration runs and tools/setup/test.sh
    // give one.
    const char* display = std::getenv("DISPLAY");
    if (GetParam() == "glx" && (!display || !*display)) GTEST_SKIP() << "DISPLAY is not set";
  }

  // A chain of one render SPU with `settings` (besides the backend under test).
  std::unique_ptr<tessera::Chain> load(std::map<std::string, std::string> settings = {}) {
    settings["backend"] = GetParam();
    std::vector<tessera::ChainEntry> entries{{"render", settings}};
    std::string error;
    auto chain = tessera::Chain::load(entries, TESSERA_SPU_DIR, host_, &error);
    EXPECT_TRUE(chain) << error;
    return chain;
  }
  static RenderSpu& spu(tessera::Chain& chain) { return static_cast<RenderSpu&>(chain.spu(0)); }

  static Rgba pixel(const tessera::DispatchTable& t, int x, int y) {
    unsigned char p[4] = {1, 2, 3, 4};
    t.glReadPixels(x, y, 1, 1, kGL_RGBA, kGL_UNSIGNED_BYTE, p);
    return {p[0], p[1], p[2], p[3]};
  }
  static Rgba pixel(const tessera::png::Image& image, int x, int y_from_bottom) {
    const uint8_t* p = image.pixel(x, image.height - 1 - y_from_bottom);
    return {p[0], p[1], p[2], p[3]};
  }

  // A context and a window of `w`x`h`, current.
  static void open(const tessera::DispatchTable& t, GLuint id, int w, int h,
                   GLuint visual = kVisualDouble | kVisualDepth) {
    t.crCreateContext(id, 0, visual, 2, 1, 0);
    t.crWindowCreate(id, visual, w, h);
    t.crMakeCurrent(id, id, id);
  }
  static void clear(const tessera::DispatchTable& t, float r, float g, float b) {
    t.glClearColor(r, g, b, 1);
    t.glClear(kGL_COLOR_BUFFER_BIT | kGL_DEPTH_BUFFER_BIT);
  }
  // A triangle with red, green and blue corners over the whole viewport's lower left half.
  static void triangle(const tessera::DispatchTable& t) {
    t.glShadeModel(kGL_SMOOTH);
    t.glBegin(kGL_TRIANGLES);
    t.glColor3f(1, 0, 0);
    t.glVertex2f(-1, -1);
    t.glColor3f(0, 1, 0);
    t.glVertex2f(1, -1);
    t.glColor3f(0, 0, 1);
    t.glVertex2f(-1, 1);
    t.glEnd();
  }

  std::string temp_dir(const std::string& name) {
    std::string d = ::testing::TempDir() + "/render_test_" + std::to_string(getpid()) + "_" +
                    GetParam() + "_" + name;
    std::filesystem::remove_all(d);
    return d;
  }

  TestHost host_;
};

TEST_P(Render, ClearsAndReadsBack) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 64, 48);
  t.glViewport(0, 0, 64, 48);
  clear(t, 0.25f, 0.5f, 0.75f);
  EXPECT_TRUE(near(pixel(t, 0, 0), {64, 128, 191, 255}));
  EXPECT_TRUE(near(pixel(t, 63, 47), {64, 128, 191, 255}));
  t.glReadBuffer(kGL_BACK);
  EXPECT_TRUE(near(pixel(t, 30, 20), {64, 128, 191, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
  t.crMakeCurrent(0, 0, 0);
}

TEST_P(Render, RendererIsLlvmpipe) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 16, 16);
  const char* renderer = reinterpret_cast<const char*>(t.glGetString(kGL_RENDERER));
  ASSERT_NE(renderer, nullptr);
  EXPECT_NE(std::strstr(renderer, "llvmpipe"), nullptr) << renderer;
  const char* version = reinterpret_cast<const char*>(t.glGetString(kGL_VERSION));
  ASSERT_NE(version, nullptr);
  EXPECT_NE(std::strstr(version, "Compatibility"), nullptr) << version;
  EXPECT_STREQ(spu(*chain).backend_name(), GetParam().c_str());
}

TEST_P(Render, DoubleBufferedWindowLooksDoubleBuffered) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 16, 16);
  GLint v = 0;
  t.glGetIntegerv(kGL_DRAW_BUFFER, &v);
  EXPECT_EQ(static_cast<GLenum>(v), kGL_BACK);
  GLboolean db = 0;
  t.glGetBooleanv(kGL_DOUBLEBUFFER, &db);
  EXPECT_EQ(db, 1);
  open(t, 2, 16, 16, kVisualDepth);
  t.glGetIntegerv(kGL_DRAW_BUFFER, &v);
  EXPECT_EQ(static_cast<GLenum>(v), kGL_FRONT);
  t.glGetBooleanv(kGL_DOUBLEBUFFER, &db);
  EXPECT_EQ(db, 0);
  // Both names select the one buffer drawn to.
  clear(t, 1, 0, 0);
  t.glReadBuffer(kGL_BACK);
  EXPECT_TRUE(near(pixel(t, 3, 3), {255, 0, 0, 255}));
  t.glReadBuffer(kGL_FRONT);
  EXPECT_TRUE(near(pixel(t, 3, 3), {255, 0, 0, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

TEST_P(Render, SmoothShadedTriangle) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 100, 100);
  t.glViewport(0, 0, 100, 100);
  clear(t, 0, 0, 0);
  triangle(t);
  // Near each corner its colour dominates; the far corner is the clear colour.
  Rgba red = pixel(t, 1, 1), green = pixel(t, 97, 1), blue = pixel(t, 1, 97);
  EXPECT_GT(red.r, 240);
  EXPECT_LT(red.g + red.b, 15);
  EXPECT_GT(green.g, 240);
  EXPECT_LT(green.r + green.b, 15);
  EXPECT_GT(blue.b, 240);
  EXPECT_LT(blue.r + blue.g, 15);
  EXPECT_TRUE(near(pixel(t, 90, 90), {0, 0, 0, 255}, 0));
  // Inside, all three mix: at (25, 25) the weights are about 0.5, 0.25, 0.25.
  Rgba mid = pixel(t, 25, 25);
  EXPECT_NEAR(mid.r, 128, 8);
  EXPECT_NEAR(mid.g, 66, 8);
  EXPECT_NEAR(mid.b, 66, 8);
  EXPECT_EQ(t.glGetError(), 0u);
}

// A colour-index image the window clips on either side, as on a wall's tiles: Mesa's own
// clipping of such images shifts or garbles them; the render SPU clips them itself.
TEST_P(Render, ClippedColourIndexImagesLandWhereTheyBelong) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 40, 20);
  t.glViewport(0, 0, 40, 20);
  clear(t, 0, 0, 0);
  const float red[2] = {1, 0}, zero[2] = {0, 0}, blue[2] = {0, 1}, one[2] = {1, 1};
  t.glPixelMapfv(0x0C72 /* I_TO_R */, 2, red);
  t.glPixelMapfv(0x0C73 /* I_TO_G */, 2, zero);
  t.glPixelMapfv(0x0C74 /* I_TO_B */, 2, blue);
  t.glPixelMapfv(0x0C75 /* I_TO_A */, 2, one);
  t.glPixelTransferi(0x0D10 /* MAP_COLOR */, 1);
  t.glPixelStorei(0x0CF5 /* UNPACK_ALIGNMENT */, 1);
  // 32x4, columns 0..15 index 0 (red), 16..31 index 1 (blue); as bits and as bytes.
  std::vector<unsigned char> bits(4 * 4), bytes(32 * 4);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) bits[std::size_t(r * 4 + c)] = c >= 2 ? 0xFF : 0;
    for (int c = 0; c < 32; ++c) bytes[std::size_t(r * 32 + c)] = c >= 16;
  }
  // Left of the window: its columns 10..31 land at 0..21.
  t.glWindowPos2i(-10, 2);
  t.glDrawPixels(32, 4, 0x1900 /* COLOR_INDEX */, 0x1A00 /* BITMAP */, bits.data());
  // Off the right edge: columns 0..9 land at 30..39.
  t.glWindowPos2i(30, 10);
  t.glDrawPixels(32, 4, 0x1900, 0x1401 /* UNSIGNED_BYTE */, bytes.data());
  t.glPixelTransferi(0x0D10, 0);
  const Rgba kRed{255, 0, 0, 255}, kBlue{0, 0, 255, 255}, kBlack{0, 0, 0, 255};
  EXPECT_TRUE(near(pixel(t, 0, 3), kRed, 0));
  EXPECT_TRUE(near(pixel(t, 5, 3), kRed, 0));
  EXPECT_TRUE(near(pixel(t, 6, 3), kBlue, 0));
  EXPECT_TRUE(near(pixel(t, 21, 3), kBlue, 0));
  EXPECT_TRUE(near(pixel(t, 22, 3), kBlack, 0));
  EXPECT_TRUE(near(pixel(t, 29, 11), kBlack, 0));
  EXPECT_TRUE(near(pixel(t, 30, 11), kRed, 0));
  EXPECT_TRUE(near(pixel(t, 39, 11), kRed, 0));
  // The raster position is where the program put it.
  float pos[4] = {};
  t.glGetFloatv(0x0B07 /* CURRENT_RASTER_POSITION */, pos);
  EXPECT_EQ(pos[0], 30);
  EXPECT_EQ(pos[1], 10);
  EXPECT_EQ(t.glGetError(), 0u);
}

TEST_P(Render, SwapWritesThePngOfWhatWasDrawn) {
  std::string dir = temp_dir("swap");
  auto chain = load({{"frame_dir", dir}});
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 3, 40, 30);
  t.glViewport(0, 0, 40, 30);
  clear(t, 0, 0, 0);
  triangle(t);
  std::vector<unsigned char> drawn(40 * 30 * 4);
  t.glReadPixels(0, 0, 40, 30, kGL_RGBA, kGL_UNSIGNED_BYTE, drawn.data());
  EXPECT_EQ(spu(*chain).swap_count(3), 0u);
  t.crSwapBuffers(3, 0);
  EXPECT_EQ(spu(*chain).swap_count(3), 1u);

  tessera::png::Image file;
  std::string error;
  ASSERT_TRUE(tessera::png::read(dir + "/frame-w3-000000.png", &file, &error)) << error;
  ASSERT_EQ(file.width, 40u);
  ASSERT_EQ(file.height, 30u);
  tessera::png::Image last;
  ASSERT_TRUE(spu(*chain).last_frame(3, &last));
  ASSERT_EQ(last.width, 40u);
  ASSERT_EQ(last.height, 30u);
  int differ = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      const unsigned char* d = &drawn[(y * 40 + x) * 4];
      Rgba f = pixel(file, x, y), l = pixel(last, x, y);
      // The file is RGB (alpha comes back as 255); last_frame keeps alpha.
      if (f.r != d[0] || f.g != d[1] || f.b != d[2] || f.a != 255) ++differ;
      if (l.r != d[0] || l.g != d[1] || l.b != d[2] || l.a != d[3]) ++differ;
    }
  EXPECT_EQ(differ, 0);
  // The file is top row first: its top left is the blue corner, its bottom left the red.
  EXPECT_GT(file.pixel(0, 0)[2], 200);
  EXPECT_GT(file.pixel(0, 29)[0], 200);
  std::filesystem::remove_all(dir);
}

TEST_P(Render, FrameEveryAndPrefix) {
  std::string dir = temp_dir("every");
  auto chain = load({{"frame_dir", dir}, {"frame_every", "2"}, {"frame_prefix", "tile"}});
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 7, 8, 8);
  for (int i = 0; i < 5; ++i) {
    clear(t, i / 4.0f, 0, 0);
    t.crSwapBuffers(7, 0);
  }
  EXPECT_EQ(spu(*chain).swap_count(7), 5u);
  for (const char* n : {"000000", "000002", "000004"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/tile-w7-" + n + ".png")) << n;
  for (const char* n : {"000001", "000003"})
    EXPECT_FALSE(std::filesystem::exists(dir + "/tile-w7-" + n + ".png")) << n;
  tessera::png::Image file;
  ASSERT_TRUE(tessera::png::read(dir + "/tile-w7-000004.png", &file));
  EXPECT_TRUE(near(pixel(file, 4, 4), {255, 0, 0, 255}));
  tessera::png::Image last;
  ASSERT_TRUE(spu(*chain).last_frame(7, &last));
  EXPECT_TRUE(near(pixel(last, 4, 4), {255, 0, 0, 255}));
  std::filesystem::remove_all(dir);
}

TEST_P(Render, BadFrameOptionsAreRefusedAtCreate) {
  std::vector<tessera::ChainEntry> entries{
      {"render", {{"backend", GetParam()}, {"frame_every", "0"}}}};
  std::string error;
  EXPECT_FALSE(tessera::Chain::load(entries, TESSERA_SPU_DIR, host_, &error));
  EXPECT_NE(error.find("frame_every"), std::string::npos) << error;
  entries[0].settings = {{"backend", GetParam()}, {"frame_prefix", "a/b"}};
  EXPECT_FALSE(tessera::Chain::load(entries, TESSERA_SPU_DIR, host_, &error));
  EXPECT_NE(error.find("frame_prefix"), std::string::npos) << error;
  entries[0].settings = {{"backend", "x11"}};
  EXPECT_FALSE(tessera::Chain::load(entries, TESSERA_SPU_DIR, host_, &error));
  EXPECT_NE(error.find("osmesa|egl|glx"), std::string::npos) << error;
}

TEST_P(Render, ResizeChangesTheFrameSize) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 20, 10);
  clear(t, 0, 1, 0);
  t.crSwapBuffers(1, 0);
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_EQ(frame.width, 20u);
  EXPECT_EQ(frame.height, 10u);

  t.crWindowSize(1, 50, 40);
  // As with GLX, the viewport stays what the program set until it sets another.
  GLint vp[4] = {};
  t.glGetIntegerv(kGL_VIEWPORT, vp);
  EXPECT_EQ(vp[2], 20);
  t.glViewport(0, 0, 50, 40);
  clear(t, 0, 0, 1);
  EXPECT_TRUE(near(pixel(t, 49, 39), {0, 0, 255, 255}));
  t.crSwapBuffers(1, 0);
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_EQ(frame.width, 50u);
  EXPECT_EQ(frame.height, 40u);
  EXPECT_TRUE(near(pixel(frame, 49, 39), {0, 0, 255, 255}));
  EXPECT_TRUE(near(pixel(frame, 0, 0), {0, 0, 255, 255}));

  // Smaller again; the same size is no change at all.
  t.crWindowSize(1, 5, 6);
  t.crWindowSize(1, 5, 6);
  t.glViewport(0, 0, 5, 6);
  clear(t, 1, 1, 0);
  t.crSwapBuffers(1, 0);
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_EQ(frame.width, 5u);
  EXPECT_EQ(frame.height, 6u);
  EXPECT_TRUE(near(pixel(frame, 4, 5), {255, 255, 0, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

// EGL_KHR_surfaceless_context: a context bound with no window (crMakeCurrent window 0) is
// current, so GL answers; its first binding with a window sets the viewport and scissor to it.
TEST_P(Render, SurfacelessBindingIsCurrentAndTheFirstWindowSetsTheViewport) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  t.crCreateContext(1, 0, kVisualDouble, 2, 1, 0);
  t.crMakeCurrent(0, 0, 1);
  GLint major = 0;
  t.glGetIntegerv(0x821B, &major);  // GL_MAJOR_VERSION: only a current context answers
  EXPECT_GE(major, 2);
  t.crWindowCreate(1, kVisualDouble, 42, 42);
  t.crMakeCurrent(1, 1, 1);
  GLint vp[4] = {}, scissor[4] = {};
  t.glGetIntegerv(kGL_VIEWPORT, vp);
  t.glGetIntegerv(0x0C10, scissor);  // GL_SCISSOR_BOX
  EXPECT_EQ(vp[2], 42);
  EXPECT_EQ(vp[3], 42);
  EXPECT_EQ(scissor[2], 42);
  EXPECT_EQ(scissor[3], 42);
  clear(t, 0, 1, 0);
  EXPECT_TRUE(near(pixel(t, 41, 41), {0, 255, 0, 255}));
  // A read window without a draw window is refused; the binding stays.
  t.crMakeCurrent(0, 1, 1);
  t.glGetIntegerv(kGL_VIEWPORT, vp);
  EXPECT_EQ(vp[2], 42);
}

TEST_P(Render, TwoContextsRenderIndependently) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 32, 32);
  clear(t, 1, 0, 0);
  t.glNewList(5, kGL_COMPILE);
  t.glClearColor(0, 1, 1, 1);
  t.glEndList();
  GLuint tex = 0;
  t.glGenTextures(1, &tex);
  t.glBindTexture(kGL_TEXTURE_2D, tex);
  EXPECT_TRUE(t.glIsList(5));

  open(t, 2, 16, 16);
  EXPECT_FALSE(t.glIsList(5));  // nothing shared
  EXPECT_FALSE(t.glIsTexture(tex));
  clear(t, 0, 1, 0);
  t.crSwapBuffers(2, 0);

  t.crMakeCurrent(1, 1, 1);
  EXPECT_TRUE(t.glIsList(5));
  EXPECT_TRUE(near(pixel(t, 5, 5), {255, 0, 0, 255}));
  t.crSwapBuffers(1, 0);

  tessera::png::Image one, two;
  ASSERT_TRUE(spu(*chain).last_frame(1, &one));
  ASSERT_TRUE(spu(*chain).last_frame(2, &two));
  EXPECT_EQ(one.width, 32u);
  EXPECT_EQ(two.width, 16u);
  EXPECT_TRUE(near(pixel(one, 20, 20), {255, 0, 0, 255}));
  EXPECT_TRUE(near(pixel(two, 10, 10), {0, 255, 0, 255}));
  EXPECT_EQ(spu(*chain).swap_count(1), 1u);
  EXPECT_EQ(spu(*chain).swap_count(2), 1u);

  // A context made to share sees the first one's display list.
  t.crCreateContext(3, 1, kVisualDouble, 2, 1, 0);
  t.crMakeCurrent(2, 2, 3);
  EXPECT_TRUE(t.glIsList(5));
  t.glCallList(5);
  t.glClear(kGL_COLOR_BUFFER_BIT);
  EXPECT_TRUE(near(pixel(t, 1, 1), {0, 255, 255, 255}));
  t.crMakeCurrent(0, 0, 0);
}

TEST_P(Render, SwapWithAnFboBoundShowsTheWindow) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 16, 16);
  clear(t, 1, 0, 1);
  GLuint fbo = 0, rb = 0;
  t.glGenFramebuffers(1, &fbo);
  t.glGenRenderbuffers(1, &rb);
  t.glBindRenderbuffer(kGL_RENDERBUFFER, rb);
  t.glRenderbufferStorage(kGL_RENDERBUFFER, kGL_RGBA8, 16, 16);
  t.glBindFramebuffer(kGL_FRAMEBUFFER, fbo);
  t.glFramebufferRenderbuffer(kGL_FRAMEBUFFER, kGL_COLOR_ATTACHMENT0, kGL_RENDERBUFFER, rb);
  clear(t, 0, 1, 0);
  t.crSwapBuffers(1, 0);
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_TRUE(near(pixel(frame, 8, 8), {255, 0, 255, 255}));
  // The program's binding is what it was.
  GLint bound = 0;
  t.glGetIntegerv(0x8CA6 /* GL_DRAW_FRAMEBUFFER_BINDING */, &bound);
  EXPECT_EQ(static_cast<GLuint>(bound), fbo);
  EXPECT_TRUE(near(pixel(t, 8, 8), {0, 255, 0, 255}));
  t.glBindFramebuffer(kGL_FRAMEBUFFER, 0);
  EXPECT_TRUE(near(pixel(t, 8, 8), {255, 0, 255, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

TEST_P(Render, BadIdsAreLoggedAndIgnored) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  // Nothing current yet: calls go nowhere harmful.
  t.glClear(kGL_COLOR_BUFFER_BIT);
  t.crSwapBuffers(1, 0);
  t.crMakeCurrent(1, 1, 1);
  t.crMakeCurrent(0, 0, 0);
  t.crDestroyContext(9);
  t.crWindowDestroy(9);
  t.crWindowSize(9, 10, 10);
  t.crCreateContext(0, 0, 0, 1, 0, 0);
  t.crWindowCreate(0, 0, 10, 10);
  t.crWindowCreate(2, 0, 0, 10);
  t.crWindowCreate(2, 0, 10, -5);
  t.crWindowCreate(2, 0, 16385, 10);
  t.crWindowCreate(2, 0, 100000, 100000);
  EXPECT_EQ(spu(*chain).swap_count(2), 0u);

  open(t, 1, 8, 8);
  clear(t, 1, 1, 1);
  t.crCreateContext(1, 0, 0, 1, 0, 0);   // exists
  t.crWindowCreate(1, 0, 4, 4);          // exists
  t.crCreateContext(4, 77, 0, 1, 0, 0);  // unknown share: made unshared
  t.crMakeCurrent(1, 1, 42);             // unknown context
  t.crMakeCurrent(42, 42, 1);            // unknown window
  t.crMakeCurrent(1, 42, 1);             // unknown read window
  t.crWindowSize(1, 0, 0);
  t.crWindowSize(1, 20000, 8);
  t.crSwapBuffers(42, 0);
  tessera::png::Image frame;
  EXPECT_FALSE(spu(*chain).last_frame(42, &frame));
  EXPECT_FALSE(spu(*chain).last_frame(1, &frame));  // not swapped yet
  // The binding survived all of that.
  EXPECT_TRUE(near(pixel(t, 7, 7), {255, 255, 255, 255}));
  t.crSwapBuffers(1, 0);
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_EQ(frame.width, 8u);

  // Destroyed while current: both live on until released, as in GLX.
  t.crDestroyContext(1);
  t.crWindowDestroy(1);
  clear(t, 0, 0, 1);
  EXPECT_TRUE(near(pixel(t, 2, 2), {0, 0, 255, 255}));
  t.crSwapBuffers(1, 0);  // no window 1 any more
  t.crMakeCurrent(1, 1, 1);
  t.crMakeCurrent(0, 0, 0);
  t.crMakeCurrent(0, 0, 0);
  t.glClear(kGL_COLOR_BUFFER_BIT);

  // GLX is not for the server side: refused, zero.
  EXPECT_EQ(t.glXGetCurrentContext(), nullptr);
  // Tessera's own barrier commands belong to crserver.
  t.glBarrierCreateCR(1, 2);
  // The ids can be used again.
  open(t, 1, 4, 4);
  clear(t, 0, 1, 0);
  EXPECT_TRUE(near(pixel(t, 1, 1), {0, 255, 0, 255}));
}

TEST_P(Render, ContextCurrentOnAnotherThreadIsRefused) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 8, 8);
  clear(t, 1, 0, 0);
  Rgba seen{};
  std::thread other([&] {
    t.crWindowCreate(2, kVisualDouble, 8, 8);
    t.crMakeCurrent(2, 2, 1);  // ctx 1 is current on the main thread
    t.crCreateContext(2, 0, kVisualDouble, 1, 0, 0);
    t.crMakeCurrent(2, 2, 2);
    clear(t, 0, 0, 1);
    seen = pixel(t, 4, 4);
    t.crSwapBuffers(2, 0);
    t.crMakeCurrent(0, 0, 0);
  });
  other.join();
  EXPECT_TRUE(near(seen, {0, 0, 255, 255}));
  EXPECT_TRUE(near(pixel(t, 4, 4), {255, 0, 0, 255}));
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(2, &frame));
  EXPECT_TRUE(near(pixel(frame, 4, 4), {0, 0, 255, 255}));
}

TEST_P(Render, ResizeFromAnotherThreadIsPickedUpAtSwap) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  t.crCreateContext(1, 0, kVisualDouble, 1, 0, 0);
  t.crWindowCreate(1, kVisualDouble, 10, 10);
  std::promise<void> bound, resized;
  tessera::png::Image frame;
  std::thread drawer([&] {
    t.crMakeCurrent(1, 1, 1);
    bound.set_value();
    resized.get_future().wait();
    t.glViewport(0, 0, 30, 20);
    clear(t, 0, 1, 0);
    t.crSwapBuffers(1, 0);
    t.crMakeCurrent(0, 0, 0);
  });
  bound.get_future().wait();
  t.crWindowSize(1, 30, 20);
  resized.set_value();
  drawer.join();
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_EQ(frame.width, 30u);
  EXPECT_EQ(frame.height, 20u);
}

TEST_P(Render, ThreadsRenderTheirOwnWindowsAtOnce) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  constexpr int kThreads = 4, kFrames = 20;
  std::vector<std::thread> threads;
  std::vector<int> wrong(kThreads, 0);
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i] {
      GLuint id = static_cast<GLuint>(i + 1);
      open(t, id, 16 + i, 16);
      for (int f = 0; f < kFrames; ++f) {
        float v = static_cast<float>((i * kFrames + f) % 255) / 255.0f;
        clear(t, v, 1 - v, 0.5f);
        Rgba p = pixel(t, 3, 3);
        int want = static_cast<int>(v * 255 + 0.5f);
        if (std::abs(p.r - want) > 1) ++wrong[i];
        t.crSwapBuffers(id, 0);
      }
      t.crMakeCurrent(0, 0, 0);
    });
  }
  for (std::thread& th : threads) th.join();
  for (int i = 0; i < kThreads; ++i) {
    EXPECT_EQ(wrong[i], 0) << "thread " << i;
    EXPECT_EQ(spu(*chain).swap_count(static_cast<GLuint>(i + 1)), static_cast<uint64_t>(kFrames));
    tessera::png::Image frame;
    ASSERT_TRUE(spu(*chain).last_frame(static_cast<GLuint>(i + 1), &frame));
    EXPECT_EQ(frame.width, static_cast<uint32_t>(16 + i));
  }
}

TEST_P(Render, InstancesKeepTheirOwnIds) {
  auto a = load();
  auto b = load();
  ASSERT_TRUE(a && b);
  open(a->head(), 1, 8, 8);
  clear(a->head(), 1, 0, 0);
  a->head().crSwapBuffers(1, 0);
  open(b->head(), 1, 4, 4);
  clear(b->head(), 0, 1, 0);
  b->head().crSwapBuffers(1, 0);
  tessera::png::Image fa, fb;
  ASSERT_TRUE(spu(*a).last_frame(1, &fa));
  ASSERT_TRUE(spu(*b).last_frame(1, &fb));
  EXPECT_EQ(fa.width, 8u);
  EXPECT_EQ(fb.width, 4u);
  EXPECT_TRUE(near(pixel(fa, 1, 1), {255, 0, 0, 255}));
  EXPECT_TRUE(near(pixel(fb, 1, 1), {0, 255, 0, 255}));
}

TEST_P(Render, FramebufferZeroIsTheWindow) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 32, 24);
  // A fresh context's viewport is the window, as with GLX.
  GLint vp[4] = {};
  t.glGetIntegerv(kGL_VIEWPORT, vp);
  EXPECT_EQ(vp[2], 32);
  EXPECT_EQ(vp[3], 24);
  GLint bound = -1;
  t.glGetIntegerv(kGL_FRAMEBUFFER_BINDING, &bound);
  EXPECT_EQ(bound, 0);
  EXPECT_EQ(t.glCheckFramebufferStatus(kGL_FRAMEBUFFER), kGL_FRAMEBUFFER_COMPLETE);
  GLint type = 0;
  t.glGetFramebufferAttachmentParameteriv(kGL_FRAMEBUFFER, kGL_BACK_LEFT,
                                          kGL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE, &type);
  EXPECT_EQ(static_cast<GLenum>(type), kGL_FRAMEBUFFER_DEFAULT);
  GLint depth_bits = 0;
  t.glGetFramebufferAttachmentParameteriv(kGL_FRAMEBUFFER, kGL_DEPTH,
                                          kGL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE, &depth_bits);
  EXPECT_EQ(depth_bits, 24);
  t.glDrawBuffer(kGL_FRONT);
  GLint v = 0;
  t.glGetIntegerv(kGL_DRAW_BUFFER, &v);
  EXPECT_EQ(static_cast<GLenum>(v), kGL_FRONT);
  t.glDrawBuffer(kGL_BACK);
  clear(t, 1, 0, 0);

  // A program FBO, drawn green, blitted to the window's right half.
  GLuint fbo = 0, rb = 0;
  t.glGenFramebuffers(1, &fbo);
  t.glGenRenderbuffers(1, &rb);
  t.glBindRenderbuffer(kGL_RENDERBUFFER, rb);
  t.glRenderbufferStorage(kGL_RENDERBUFFER, kGL_RGBA8, 32, 24);
  t.glBindFramebuffer(kGL_FRAMEBUFFER, fbo);
  t.glFramebufferRenderbuffer(kGL_FRAMEBUFFER, kGL_COLOR_ATTACHMENT0, kGL_RENDERBUFFER, rb);
  t.glGetIntegerv(kGL_FRAMEBUFFER_BINDING, &bound);
  EXPECT_EQ(static_cast<GLuint>(bound), fbo);
  clear(t, 0, 1, 0);
  t.glBindFramebuffer(kGL_DRAW_FRAMEBUFFER, 0);
  t.glBlitFramebuffer(16, 0, 32, 24, 16, 0, 32, 24, kGL_COLOR_BUFFER_BIT, kGL_NEAREST);
  t.glBindFramebuffer(kGL_READ_FRAMEBUFFER, 0);
  EXPECT_TRUE(near(pixel(t, 4, 4), {255, 0, 0, 255}));
  EXPECT_TRUE(near(pixel(t, 28, 4), {0, 255, 0, 255}));

  // Deleting the bound FBO leaves the window bound.
  t.glBindFramebuffer(kGL_FRAMEBUFFER, fbo);
  t.glDeleteFramebuffers(1, &fbo);
  t.glGetIntegerv(kGL_FRAMEBUFFER_BINDING, &bound);
  EXPECT_EQ(bound, 0);
  EXPECT_TRUE(near(pixel(t, 28, 4), {0, 255, 0, 255}));
  clear(t, 0, 0, 1);
  EXPECT_TRUE(near(pixel(t, 4, 4), {0, 0, 255, 255}));
  t.crSwapBuffers(1, 0);
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_TRUE(near(pixel(frame, 4, 4), {0, 0, 255, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

TEST(RenderGlx, ABadDisplayIsNamed) {
  TestHost host;
  std::vector<tessera::ChainEntry> entries{{"render", {{"backend", "glx"}, {"display", ":4711"}}}};
  std::string error;
  EXPECT_FALSE(tessera::Chain::load(entries, TESSERA_SPU_DIR, host, &error));
  EXPECT_NE(error.find("cannot open the X display ':4711'"), std::string::npos) << error;
}

// OSMesa keeps the pixels with the context: the osmesa backend hands the window's contents
// over (osmesa_handover.h).
TEST_P(Render, ContextsShareTheWindowTheyDrawTo) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  // Context 1 clears and draws a near triangle; context 2, sharing nothing, draws a far quad
  // over everything with the depth test on: only what context 1 left at depth 1 takes it.
  open(t, 1, 32, 32);
  t.glEnable(kGL_DEPTH_TEST);
  clear(t, 1, 0, 0);
  t.glColor3f(0, 1, 0);
  t.glBegin(kGL_TRIANGLES);
  t.glVertex3f(-1, -1, 0);
  t.glVertex3f(1, -1, 0);
  t.glVertex3f(-1, 1, 0);
  t.glEnd();
  t.crCreateContext(2, 0, kVisualDouble | kVisualDepth, 2, 1, 0);
  t.crMakeCurrent(1, 1, 2);
  EXPECT_TRUE(near(pixel(t, 2, 2), {0, 255, 0, 255}));
  t.glEnable(kGL_DEPTH_TEST);
  t.glColor3f(0, 0, 1);
  t.glBegin(kGL_QUADS);
  t.glVertex3f(-1, -1, 0.5f);
  t.glVertex3f(1, -1, 0.5f);
  t.glVertex3f(1, 1, 0.5f);
  t.glVertex3f(-1, 1, 0.5f);
  t.glEnd();
  t.crSwapBuffers(1, 0);
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_TRUE(near(pixel(frame, 2, 2), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(frame, 30, 30), {0, 0, 255, 255}));
  t.crMakeCurrent(1, 1, 1);
  EXPECT_TRUE(near(pixel(t, 30, 30), {0, 0, 255, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

// glx-multithread: contexts of two more threads draw into the window the first thread's
// context stays current on; each one finishes before the next begins, as GLX asks.
TEST_P(Render, ContextsOfOtherThreadsDrawIntoTheSameWindow) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 40, 20);
  clear(t, 0.5f, 0.5f, 0.5f);
  t.glFinish();
  for (GLuint id : {2u, 3u}) {
    std::thread([&, id] {
      t.crCreateContext(id, 0, kVisualDouble | kVisualDepth, 2, 1, 0);
      t.crMakeCurrent(1, 1, id);
      t.glEnable(kGL_SCISSOR_TEST);
      t.glScissor(id == 2 ? 5 : 25, 5, 10, 10);
      clear(t, 0, 1, 0);
      t.glFinish();
      t.crMakeCurrent(0, 0, 0);
      t.crDestroyContext(id);
    }).join();
  }
  EXPECT_TRUE(near(pixel(t, 10, 10), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(t, 30, 10), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(t, 20, 10), {128, 128, 128, 255}));
  t.crSwapBuffers(1, 0);
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_TRUE(near(pixel(frame, 10, 10), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(frame, 30, 10), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(frame, 2, 2), {128, 128, 128, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

// One context drawing into two windows of one size, by turns: each keeps its own picture
// and depth.
TEST_P(Render, OneContextTakesTurnsAtTwoWindowsOfOneSize) {
  // Measured: reading window 1 again gives black there, colour and depth (two X windows of
  // one size at one place on Xvfb); not looked into, as a wall's glx servers show one window.
  if (GetParam() == "glx") GTEST_SKIP() << "the glx backend loses the covered window's pixels";
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 24, 24);
  t.crWindowCreate(2, kVisualDouble | kVisualDepth, 24, 24);
  t.glClearDepth(0.25);
  clear(t, 1, 0, 0);
  t.crMakeCurrent(2, 2, 1);
  t.glClearDepth(1);
  clear(t, 0, 1, 0);
  t.crMakeCurrent(1, 1, 1);
  EXPECT_TRUE(near(pixel(t, 3, 3), {255, 0, 0, 255}));
  float depth = 0;
  t.glReadPixels(3, 3, 1, 1, kGL_DEPTH_COMPONENT, kGL_FLOAT, &depth);
  EXPECT_NEAR(depth, 0.25, 0.01);
  t.crSwapBuffers(1, 0);
  t.crMakeCurrent(2, 2, 1);
  EXPECT_TRUE(near(pixel(t, 3, 3), {0, 255, 0, 255}));
  t.crSwapBuffers(2, 0);
  tessera::png::Image one, two;
  ASSERT_TRUE(spu(*chain).last_frame(1, &one));
  ASSERT_TRUE(spu(*chain).last_frame(2, &two));
  EXPECT_TRUE(near(pixel(one, 20, 20), {255, 0, 0, 255}));
  EXPECT_TRUE(near(pixel(two, 20, 20), {0, 255, 0, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

TEST_P(Render, WindowTileNamesItsFrames) {
  std::string dir = temp_dir("tile");
  auto chain = load({{"frame_dir", dir}});
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 3, 40, 30);
  t.crWindowTile(3, 12, 40, 0, 40, 30);
  clear(t, 0, 1, 0);
  t.crSwapBuffers(3, 0);
  t.crSwapBuffers(3, 0);
  // A window without a tile, and bad tiles that leave a window as it was.
  open(t, 4, 8, 8);
  t.crWindowTile(99, 1, 0, 0, 8, 8);  // no such window
  t.crWindowTile(4, -1, 0, 0, 8, 8);
  t.crWindowTile(4, 2, 0, 0, -8, 8);
  t.crWindowTile(4, 2, 0, 0, 8, 0);
  t.crWindowTile(4, 2, -1, 0, 8, 8);
  t.crSwapBuffers(4, 0);
  for (const char* n :
       {"frame-tile12-000000.png", "frame-tile12-000001.png", "frame-w4-000000.png"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + n)) << n;
  for (const char* n : {"frame-w3-000000.png", "frame-tile2-000000.png", "frame-tile-1-000000.png"})
    EXPECT_FALSE(std::filesystem::exists(dir + "/" + n)) << n;
  tessera::png::Image file;
  ASSERT_TRUE(tessera::png::read(dir + "/frame-tile12-000001.png", &file));
  EXPECT_EQ(file.width, 40u);
  EXPECT_TRUE(near(pixel(file, 5, 5), {0, 255, 0, 255}));
  // A tile given later renames the frames from then on; the swap count goes on.
  t.crWindowTile(4, 0, 0, 0, 8, 8);
  t.crSwapBuffers(4, 0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/frame-tile0-000001.png"));
  std::filesystem::remove_all(dir);
}

// What piglit's gl-1.0-front-invalidate-back does: the front keeps what was drawn to it
// while the back is cleared.
TEST_P(Render, FrontAndBackAreTwoBuffers) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 24, 16, kVisualDouble);
  t.glDrawBuffer(kGL_FRONT);
  t.glClearColor(0, 1, 0, 1);
  t.glClear(kGL_COLOR_BUFFER_BIT);
  t.glDrawBuffer(kGL_BACK);
  t.glDrawBuffer(kGL_FRONT);
  t.glReadBuffer(kGL_BACK);
  t.glDrawBuffer(kGL_BACK);
  t.glClearColor(1, 0, 0, 1);
  t.glClear(kGL_COLOR_BUFFER_BIT);
  t.glReadBuffer(kGL_FRONT);
  EXPECT_TRUE(near(pixel(t, 0, 0), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(t, 23, 15), {0, 255, 0, 255}));
  GLint v = 0;
  t.glGetIntegerv(kGL_READ_BUFFER, &v);
  EXPECT_EQ(static_cast<GLenum>(v), kGL_FRONT);
  t.glGetIntegerv(kGL_DRAW_BUFFER, &v);
  EXPECT_EQ(static_cast<GLenum>(v), kGL_BACK);
  t.glGetIntegerv(kGL_READ_FRAMEBUFFER_BINDING, &v);
  EXPECT_EQ(v, 0);
  // Framebuffer 0's attachments answer while the front is read (piglit asks before it reads).
  v = 0;
  t.glGetFramebufferAttachmentParameteriv(0x8CA8 /* GL_READ_FRAMEBUFFER */, 0x0400 /* FRONT_LEFT */,
                                          0x8212 /* GL_FRAMEBUFFER_ATTACHMENT_RED_SIZE */, &v);
  EXPECT_EQ(v, 8);
  EXPECT_EQ(t.glGetError(), 0u);
  // Binding framebuffer 0 again still reads the front.
  t.glBindFramebuffer(kGL_FRAMEBUFFER, 0);
  EXPECT_TRUE(near(pixel(t, 5, 5), {0, 255, 0, 255}));
  t.glReadBuffer(kGL_BACK);
  EXPECT_TRUE(near(pixel(t, 5, 5), {255, 0, 0, 255}));
  // Copying from the front into the back works with the two selected.
  t.glReadBuffer(kGL_FRONT);
  t.glRasterPos2f(-1, -1);
  t.glCopyPixels(0, 0, 12, 16, 0x1800 /* GL_COLOR */);
  t.glReadBuffer(kGL_BACK);
  EXPECT_TRUE(near(pixel(t, 2, 2), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(t, 20, 2), {255, 0, 0, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
  // The swap shows the back buffer, whichever buffer is selected.
  t.glDrawBuffer(kGL_FRONT);
  t.crSwapBuffers(1, 0);
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  EXPECT_TRUE(near(pixel(frame, 2, 2), {0, 255, 0, 255}));
  EXPECT_TRUE(near(pixel(frame, 20, 2), {255, 0, 0, 255}));
  // glx: the front is the driver's; Mesa's drisw under Xvfb was seen to give the front as it
  // was before the swap here.
  if (GetParam() == "glx") return;
  t.glReadBuffer(kGL_FRONT);
  EXPECT_TRUE(near(pixel(t, 20, 2), {255, 0, 0, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

TEST_P(Render, SwapCopiesBackToFront) {
  // The glx backend's front buffer is the X window, read back by the driver; Mesa's drisw
  // under Xvfb was seen to read black there after a swap.
  if (GetParam() == "glx") GTEST_SKIP() << "the front is the driver's";
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 16, 16);
  clear(t, 0, 0, 1);
  t.crSwapBuffers(1, 0);
  // What piglit's read-front does: the front is the frame just swapped.
  t.glReadBuffer(kGL_FRONT);
  EXPECT_TRUE(near(pixel(t, 8, 8), {0, 0, 255, 255}));
  clear(t, 1, 1, 0);  // the back
  EXPECT_TRUE(near(pixel(t, 8, 8), {0, 0, 255, 255}));
  t.glReadBuffer(kGL_BACK);
  EXPECT_TRUE(near(pixel(t, 8, 8), {255, 255, 0, 255}));
  t.crSwapBuffers(1, 0);
  t.glReadBuffer(kGL_FRONT);
  EXPECT_TRUE(near(pixel(t, 8, 8), {255, 255, 0, 255}));
  // Drawing into the front shares the depth buffer with the back, as in GLX: a far quad
  // drawn into the front is hidden where the back's near triangle set the depth.
  t.glReadBuffer(kGL_BACK);
  t.glEnable(kGL_DEPTH_TEST);
  t.glDepthFunc(kGL_LESS);
  clear(t, 0, 0, 0);
  t.glColor3f(1, 1, 1);
  t.glBegin(kGL_TRIANGLES);
  t.glVertex3f(-1, -1, -0.5f);
  t.glVertex3f(1, -1, -0.5f);
  t.glVertex3f(-1, 1, -0.5f);
  t.glEnd();
  t.glDrawBuffer(kGL_FRONT);
  t.glColor3f(1, 0, 1);
  t.glBegin(kGL_QUADS);
  t.glVertex3f(-1, -1, 0.5f);
  t.glVertex3f(1, -1, 0.5f);
  t.glVertex3f(1, 1, 0.5f);
  t.glVertex3f(-1, 1, 0.5f);
  t.glEnd();
  t.glReadBuffer(kGL_FRONT);
  EXPECT_TRUE(near(pixel(t, 1, 1), {255, 255, 0, 255}));    // hidden: still the old front
  EXPECT_TRUE(near(pixel(t, 14, 14), {255, 0, 255, 255}));  // drawn
  t.glReadBuffer(kGL_BACK);
  EXPECT_TRUE(near(pixel(t, 1, 1), {255, 255, 255, 255}));
  EXPECT_TRUE(near(pixel(t, 14, 14), {0, 0, 0, 255}));
  // Both at once.
  t.glDisable(kGL_DEPTH_TEST);
  t.glDrawBuffer(kGL_FRONT_AND_BACK);
  t.glClearColor(0, 1, 1, 1);
  t.glClear(kGL_COLOR_BUFFER_BIT);
  EXPECT_TRUE(near(pixel(t, 3, 3), {0, 255, 255, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
}

// The auto backend: a core-profile and a compatibility context, each made by its own
// implementation, take turns on one thread, drawing into windows of their own; each one's
// GL is its own, and one is destroyed while the other is current.
// GL_FRONT_AND_BACK draws into both colour buffers with the window's one depth buffer, and
// each buffer keeps what was drawn into it alone (osmesa: both_fbo stands in for framebuffer
// 0 meanwhile, and the depth drawn there is OSMesa's again afterwards).
TEST_P(Render, FrontAndBackDrawsBoth) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 32, 16, kVisualDouble | kVisualDepth);
  auto quad = [&](float x0, float x1, float z) {
    t.glBegin(kGL_QUADS);
    t.glVertex3f(x0, -1, z);
    t.glVertex3f(x1, -1, z);
    t.glVertex3f(x1, 1, z);
    t.glVertex3f(x0, 1, z);
    t.glEnd();
  };
  t.glDrawBuffer(kGL_FRONT);
  clear(t, 0, 1, 0);
  t.glDrawBuffer(kGL_BACK);
  clear(t, 0, 0, 1);
  // glClearBuffer clears the back buffer selected (osmesa's one buffer is its front left).
  const GLfloat red[] = {1, 0, 0, 1};
  t.glClearBufferfv(0x1800 /* GL_COLOR */, 0, red);
  t.glDrawBuffer(kGL_FRONT_AND_BACK);
  GLint v = -1;
  t.glGetIntegerv(kGL_DRAW_BUFFER, &v);
  EXPECT_EQ(static_cast<GLenum>(v), kGL_FRONT_AND_BACK);
  t.glGetIntegerv(kGL_FRAMEBUFFER_BINDING, &v);
  EXPECT_EQ(v, 0);
  t.glClearDepth(0.5);
  t.glClear(kGL_DEPTH_BUFFER_BIT);
  t.glEnable(kGL_DEPTH_TEST);
  t.glDepthFunc(kGL_LESS);
  t.glColor3f(1, 1, 0);
  quad(-1, 1, 0.8f);  // behind the cleared depth: not drawn
  t.glColor3f(0, 0, 1);
  quad(0, 1, -0.5f);  // the right half of both buffers
  for (GLenum buf : {kGL_FRONT, kGL_BACK}) {
    t.glReadBuffer(buf);
    Rgba left = buf == kGL_FRONT ? Rgba{0, 255, 0, 255} : Rgba{255, 0, 0, 255};
    EXPECT_TRUE(near(pixel(t, 4, 8), left)) << (buf == kGL_FRONT ? "front" : "back");
    EXPECT_TRUE(near(pixel(t, 28, 8), {0, 0, 255, 255})) << (buf == kGL_FRONT ? "front" : "back");
  }
  // The depth cleared while drawing to both stays the window's.
  t.glDrawBuffer(kGL_BACK);
  t.glGetIntegerv(kGL_DRAW_BUFFER, &v);
  EXPECT_EQ(static_cast<GLenum>(v), kGL_BACK);
  t.glColor3f(1, 1, 0);
  quad(-1, 1, 0.8f);
  t.glReadBuffer(kGL_BACK);
  EXPECT_TRUE(near(pixel(t, 4, 8), {255, 0, 0, 255}));
  // glClearBuffer of draw buffer 0 clears both too (gl30basic).
  t.glDrawBuffer(kGL_FRONT_AND_BACK);
  const GLfloat magenta[] = {1, 0, 1, 1};
  t.glClearBufferfv(0x1800 /* GL_COLOR */, 0, magenta);
  for (GLenum buf : {kGL_FRONT, kGL_BACK}) {
    t.glReadBuffer(buf);
    EXPECT_TRUE(near(pixel(t, 4, 8), {255, 0, 255, 255})) << (buf == kGL_FRONT ? "front" : "back");
  }
  EXPECT_EQ(t.glGetError(), 0u);
  t.crMakeCurrent(0, 0, 0);
  t.crDestroyContext(1);
  t.crWindowDestroy(1);
}

// Two quads drawn with glBegin/glEnd, placed by a uniform block that glBufferSubData changes
// between them, land in two places (Mesa 22.3 alone draws both with the second contents:
// immediate_flush.h).
TEST_P(Render, ImmediateModeDrawsBeforeABufferWrite) {
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  open(t, 1, 64, 64, kVisualDouble);
  const char* vs =
      "#version 140\n#extension GL_ARB_compatibility : require\nuniform B { vec2 pos; };\n"
      "void main() { gl_Position = vec4(gl_Vertex.xy * 0.25 + pos, 0, 1); }\n";
  const char* fs = "#version 140\nout vec4 o;\nvoid main() { o = vec4(1); }\n";
  GLuint p = t.glCreateProgram(), a = t.glCreateShader(0x8B31), b = t.glCreateShader(0x8B30);
  t.glShaderSource(a, 1, &vs, nullptr);
  t.glCompileShader(a);
  t.glShaderSource(b, 1, &fs, nullptr);
  t.glCompileShader(b);
  t.glAttachShader(p, a);
  t.glAttachShader(p, b);
  t.glLinkProgram(p);
  GLint linked = 0;
  t.glGetProgramiv(p, 0x8B82 /* GL_LINK_STATUS */, &linked);
  ASSERT_EQ(linked, 1);
  t.glUseProgram(p);
  GLuint ub = 0;
  t.glGenBuffers(1, &ub);
  const GLenum kUniformBuffer = 0x8A11;
  t.glBindBuffer(kUniformBuffer, ub);
  t.glBufferData(kUniformBuffer, 16, nullptr, 0x88E8 /* GL_DYNAMIC_DRAW */);
  t.glBindBufferBase(kUniformBuffer, 0, ub);
  clear(t, 0, 0, 0);
  const float pos[2][2] = {{-0.5f, -0.5f}, {0.5f, 0.5f}};
  for (const auto& at : pos) {
    t.glBufferSubData(kUniformBuffer, 0, 8, at);
    t.glBegin(kGL_QUADS);
    t.glVertex2f(-1, -1);
    t.glVertex2f(1, -1);
    t.glVertex2f(1, 1);
    t.glVertex2f(-1, 1);
    t.glEnd();
  }
  EXPECT_TRUE(near(pixel(t, 16, 16), {255, 255, 255, 255}));
  EXPECT_TRUE(near(pixel(t, 48, 48), {255, 255, 255, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
  t.crMakeCurrent(0, 0, 0);
  t.crDestroyContext(1);
  t.crWindowDestroy(1);
}

// A multisample window (visual bit 32, 4 samples in bits 8-15) antialiases: along the edge of
// a triangle over half the window some pixels are neither the triangle's colour nor the
// background, in glReadPixels, in the frame a swap shows, and for another context that binds
// the window after the first (which sees the resolved pixels).
TEST_P(Render, MultisampleWindowAntialiases) {
  if (GetParam() == "osmesa") GTEST_SKIP() << "OSMesa has no multisample buffers";
  if (GetParam() == "glx")
    GTEST_SKIP() << "under Xvfb, Mesa's multisample GLX visuals were measured to draw aliased";
  auto chain = load();
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  const GLuint visual =
      kVisualDouble | kVisualDepth | tessera::render::kVisualMultisample | 4u << 8;
  open(t, 1, 32, 32, visual);
  GLint samples = 0;
  t.glGetIntegerv(kGL_SAMPLES, &samples);
  EXPECT_EQ(samples, 4);
  t.glClearColor(0, 0, 0, 1);
  t.glClear(kGL_COLOR_BUFFER_BIT | kGL_DEPTH_BUFFER_BIT);
  t.glColor3f(1, 1, 1);
  t.glBegin(kGL_TRIANGLES);
  t.glVertex2f(-1, -1);
  t.glVertex2f(1, -1);
  t.glVertex2f(-1, 1);
  t.glEnd();
  // The pixels on the diagonal, as glReadPixels gives them.
  auto diagonal = [&] {
    std::vector<int> reds;
    for (int i = 0; i < 32; ++i) reds.push_back(pixel(t, i, 31 - i).r);
    return reds;
  };
  auto blended = [](const std::vector<int>& reds) {
    int n = 0;
    for (int r : reds) n += r > 10 && r < 245;
    return n;
  };
  std::vector<int> drawn = diagonal();
  EXPECT_GE(blended(drawn), 16) << "the diagonal's edge pixels are not blended";
  EXPECT_TRUE(near(pixel(t, 2, 2), {255, 255, 255, 255}));
  EXPECT_TRUE(near(pixel(t, 30, 30), {0, 0, 0, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
  t.crSwapBuffers(1, 0);
  tessera::png::Image frame;
  ASSERT_TRUE(spu(*chain).last_frame(1, &frame));
  int same = 0;
  for (int i = 0; i < 32; ++i) same += pixel(frame, i, 31 - i).r == drawn[i];
  EXPECT_EQ(same, 32) << "the frame shows other pixels than glReadPixels read";
  // Another context bound to the window sees them.
  t.crCreateContext(2, 0, visual, 2, 1, 0);
  t.crMakeCurrent(1, 1, 2);
  EXPECT_EQ(diagonal(), drawn);
  EXPECT_EQ(t.glGetError(), 0u);
  t.crMakeCurrent(0, 0, 0);
  t.crDestroyContext(2);
  t.crDestroyContext(1);
  t.crWindowDestroy(1);
}

// A chain of one render SPU with the auto backend.
std::unique_ptr<tessera::Chain> auto_chain(TestHost& host) {
  std::string error;
  auto chain =
      tessera::Chain::load({{"render", {{"backend", "auto"}}}}, TESSERA_SPU_DIR, host, &error);
  EXPECT_TRUE(chain) << error;
  return chain;
}

// A forward-compatible GL 3.0 context (which OSMesa cannot make) is egl's, and says so.
TEST(RenderAuto, ForwardCompatibleContextSaysSo) {
  TestHost host;
  auto chain = auto_chain(host);
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  const GLuint visual = kVisualDouble | kVisualDepth;
  t.crCreateContext(1, 0, visual, 3, 0, (2 << 16) | 2);
  t.crWindowCreate(1, visual, 16, 16);
  t.crMakeCurrent(1, 1, 1);
  GLint flags = 0;
  t.glGetIntegerv(0x821E /* GL_CONTEXT_FLAGS */, &flags);
  EXPECT_EQ(flags & 1, 1) << flags;  // GL_CONTEXT_FLAG_FORWARD_COMPATIBLE_BIT
  t.glClearColor(0, 1, 0, 1);
  t.glClear(kGL_COLOR_BUFFER_BIT);
  unsigned char p[4] = {};
  t.glReadPixels(4, 4, 1, 1, kGL_RGBA, kGL_UNSIGNED_BYTE, p);
  EXPECT_TRUE(near({p[0], p[1], p[2], p[3]}, {0, 255, 0, 255}));
  EXPECT_EQ(t.glGetError(), 0u);
  t.crMakeCurrent(0, 0, 0);
  t.crDestroyContext(1);
  t.crWindowDestroy(1);
}

TEST(RenderAuto, CoreAndCompatibilityContextsTakeTurns) {
  TestHost host;
  auto chain = auto_chain(host);
  ASSERT_TRUE(chain);
  const tessera::DispatchTable& t = chain->head();
  auto version = [&] {
    const auto* v = reinterpret_cast<const char*>(t.glGetString(kGL_VERSION));
    return std::string(v ? v : "");
  };
  auto read = [&](int x, int y) {
    unsigned char p[4] = {1, 2, 3, 4};
    t.glReadPixels(x, y, 1, 1, kGL_RGBA, kGL_UNSIGNED_BYTE, p);
    return Rgba{p[0], p[1], p[2], p[3]};
  };
  const GLuint visual = kVisualDouble | kVisualDepth;
  for (int round = 0; round < 2; ++round) {
    const GLuint compat = 1 + 10 * round, core = 2 + 10 * round;
    t.crCreateContext(compat, 0, visual, 2, 1, 0);
    t.crCreateContext(core, 0, visual, 3, 2, 1);
    t.crWindowCreate(compat, visual, 32, 32);
    t.crWindowCreate(core, visual, 32, 32);
    t.crMakeCurrent(compat, compat, compat);
    EXPECT_NE(version().find("Compatibility"), std::string::npos) << version();
    t.glClearColor(1, 0, 0, 1);
    t.glClear(kGL_COLOR_BUFFER_BIT);
    t.crMakeCurrent(core, core, core);
    EXPECT_NE(version().find("Core"), std::string::npos) << version();
    t.glClearColor(0, 0, 1, 1);
    t.glClear(kGL_COLOR_BUFFER_BIT);
    EXPECT_TRUE(near(read(5, 5), {0, 0, 255, 255}));
    t.crMakeCurrent(compat, compat, compat);
    EXPECT_TRUE(near(read(5, 5), {255, 0, 0, 255}));
    // glBegin exists in the compatibility context only.
    t.glBegin(kGL_TRIANGLES);
    t.glEnd();
    EXPECT_EQ(t.glGetError(), 0u);
    t.crSwapBuffers(compat, 0);
    t.crMakeCurrent(core, core, core);
    t.crSwapBuffers(core, 0);
    t.crDestroyContext(compat);  // while the core context is current here
    t.crWindowDestroy(compat);
    EXPECT_TRUE(near(read(5, 5), {0, 0, 255, 255}));
    EXPECT_EQ(t.glGetError(), 0u);
    t.crMakeCurrent(0, 0, 0);
    t.crDestroyContext(core);
    t.crWindowDestroy(core);
  }
  auto& render = static_cast<RenderSpu&>(chain->spu(0));
  EXPECT_STREQ(render.backend_name(), "auto");
}

INSTANTIATE_TEST_SUITE_P(Backends, Render, ::testing::Values("auto", "osmesa", "egl", "glx"),
                         [](const auto& info) { return info.param; });

}  // namespace
