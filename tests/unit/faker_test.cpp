// The faker loaded into this process with the null SPU behind it: GetProcAddress, the
// no-context refusal, contexts made behind its back, and the dlopen hook.

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include "tessera/dispatch_table.h"

namespace {

class Faker : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("CR_SPU_CHAIN", "null", 1);
    setenv("CR_SPU_DIR", TESSERA_SPU_DIR, 1);
    handle = dlopen(TESSERA_FAKER_PATH, RTLD_NOW | RTLD_LOCAL);
    ASSERT_NE(handle, nullptr) << dlerror();
  }
  template <class F>
  static F sym(const char* name) {
    return reinterpret_cast<F>(dlsym(handle, name));
  }
  static void* handle;
};
void* Faker::handle = nullptr;

using GetProc = void (*(*)(const GLubyte*))();

TEST_F(Faker, ExportsTheWholeGlvndApi) {
  for (const char* n : {"glBegin", "glDrawElementsInstancedBaseVertexBaseInstance",
                        "glXCreateContextAttribsARB", "glXSwapIntervalMESA", "glXGetProcAddress",
                        "glBufferDataSysmem", "glXGetScreenDriver", "glBarrierCreateCR"})
    EXPECT_NE(dlsym(handle, n), nullptr) << n;
}

TEST_F(Faker, GetProcAddressReturnsOurEntryPoints) {
  auto gpa = sym<GetProc>("glXGetProcAddressARB");
  ASSERT_NE(gpa, nullptr);
  for (const char* n : {"glBegin", "glClear", "glGenBuffers", "glXMakeCurrent", "glSemaphorePCR"})
    EXPECT_EQ(reinterpret_cast<void*>(gpa(reinterpret_cast<const GLubyte*>(n))), dlsym(handle, n))
        << n;
  EXPECT_EQ(gpa(reinterpret_cast<const GLubyte*>("glNoSuchCommandEXT")), nullptr);
  EXPECT_EQ(sym<GetProc>("glXGetProcAddress")(reinterpret_cast<const GLubyte*>("glEnd")),
            reinterpret_cast<void (*)()>(dlsym(handle, "glEnd")));
}

TEST_F(Faker, GlCallsWithoutOurContextAreRefusedThenWorkOnceCurrent) {
  auto gen_lists = sym<GLuint (*)(GLsizei)>("glGenLists");
  auto create = sym<GLXContext (*)(Display*, XVisualInfo*, GLXContext, Bool)>("glXCreateContext");
  auto make_current = sym<Bool (*)(Display*, GLXDrawable, GLXContext)>("glXMakeCurrent");
  testing::internal::CaptureStderr();
  EXPECT_EQ(gen_lists(1), 0u);  // refused: no context yet
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("glGenLists: called with no current GL context made through Tessera"),
            std::string::npos)
      << err;

  // A context the faker never saw is not made current.
  testing::internal::CaptureStderr();
  EXPECT_FALSE(make_current(nullptr, 1, reinterpret_cast<GLXContext>(0x1234)));
  err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("was not created through Tessera"), std::string::npos) << err;

  GLXContext ctx = create(nullptr, nullptr, nullptr, True);
  ASSERT_NE(ctx, nullptr);
  ASSERT_TRUE(make_current(nullptr, 1, ctx));
  EXPECT_NE(gen_lists(1), 0u);  // the null SPU answers now
  ASSERT_TRUE(make_current(nullptr, 0, nullptr));
  testing::internal::CaptureStderr();
  EXPECT_EQ(gen_lists(1), 0u);  // released: refused again (reported once per command)
  testing::internal::GetCapturedStderr();
}

TEST_F(Faker, DlopenOfLibGLByNameGivesTheFaker) {
  auto hooked_dlopen = sym<void* (*)(const char*, int)>("dlopen");
  ASSERT_NE(hooked_dlopen, nullptr);
  for (const char* n : {"libGL.so.1", "libGL.so"}) {
    void* h = hooked_dlopen(n, RTLD_NOW);
    ASSERT_NE(h, nullptr) << n;
    EXPECT_NE(dlsym(h, "tessera_faker_marker"), nullptr) << n;
    EXPECT_EQ(dlsym(h, "glBegin"), dlsym(handle, "glBegin")) << n;
  }
  // Anything else, including the system libGL by full path, is the real thing.
  void* real = hooked_dlopen(TESSERA_SYSTEM_GL, RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(real, nullptr);
  EXPECT_NE(dlsym(real, "glBegin"), dlsym(handle, "glBegin"));
}

}  // namespace
