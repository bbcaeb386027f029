// The SPU loader in-process: chains built from the real SPU modules in build/lib/spu.

#include <gtest/gtest.h>

#include "tessera/spu/chain.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace {

class TestHost : public tessera::SpuHost {
 public:
  void enter() override { ++depth; }
  void leave() override { --depth; }
  std::string process_name() const override { return "test"; }
  int depth = 0;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::unique_ptr<tessera::Chain> load(const std::string& chain, const std::string& options,
                                     std::string* error) {
  static TestHost host;
  std::vector<tessera::ChainEntry> entries;
  if (!tessera::parse_chain_spec(chain, options, &entries, error)) return nullptr;
  return tessera::Chain::load(entries, TESSERA_SPU_DIR, host, error);
}

TEST(Chain, SameSpuTwiceKeepsSeparateState) {
  std::string a = testing::TempDir() + "/print_a.log", b = testing::TempDir() + "/print_b.log";
  std::string error;
  auto chain =
      load("print,print,null",
           "0.file=" + a + ";0.filter=glClear*;1.file=" + b + ";1.filter=glBegin,glEnd", &error);
  ASSERT_TRUE(chain) << error;
  const tessera::DispatchTable& t = chain->head();
  t.glClear(0x4000);
  t.glBegin(0x0004);
  t.glVertex3f(1, 2, 3);
  t.glEnd();
  t.glClearColor(0, 0.5f, 1, 1);
  chain->shutdown();
  EXPECT_EQ(slurp(a), "glClear(GL_COLOR_BUFFER_BIT)\nglClearColor(0, 0.5, 1, 1)\n");
  EXPECT_EQ(slurp(b), "glBegin(GL_TRIANGLES)\nglEnd()\n");
}

TEST(Chain, UnimplementedSlotsFallThroughToTheNextSpu) {
  std::string error;
  auto chain = load("print,null", "print.filter=glClear", &error);
  ASSERT_TRUE(chain) << error;
  const tessera::RawSlot* head = tessera::raw_slots(chain->head());
  const tessera::RawSlot* last = tessera::raw_slots(chain->spu(1).table);
  // glVertex3f is not printed: the head's slot is the null SPU's own function and instance,
  // so the call costs nothing in print.
  EXPECT_EQ(head[tessera::slot::glVertex3f].fn, last[tessera::slot::glVertex3f].fn);
  EXPECT_EQ(head[tessera::slot::glVertex3f].self, last[tessera::slot::glVertex3f].self);
  EXPECT_NE(head[tessera::slot::glClear].fn, last[tessera::slot::glClear].fn);
}

TEST(Chain, NullAnswersQueries) {
  std::string error;
  auto chain = load("null", "", &error);
  ASSERT_TRUE(chain) << error;
  const tessera::DispatchTable& t = chain->head();
  GLint vp[4] = {7, 7, 7, 7};
  t.glGetIntegerv(0x0BA2 /* GL_VIEWPORT */, vp);
  EXPECT_EQ(vp[0] + vp[1] + vp[2] + vp[3], 0);
  GLuint names[3] = {};
  t.glGenTextures(3, names);
  EXPECT_NE(names[0], names[1]);
  EXPECT_EQ(t.glGetError(), 0u);
  EXPECT_NE(t.glXCreateContext(nullptr, nullptr, nullptr, 1), nullptr);
}

TEST(Chain, UnknownSpuListsTheSpusThereAre) {
  std::string error;
  EXPECT_FALSE(load("print,nosuchspu", "", &error));
  EXPECT_NE(error.find("unknown SPU 'nosuchspu'"), std::string::npos) << error;
  EXPECT_NE(error.find("passthrough"), std::string::npos) << error;
  EXPECT_NE(error.find("null"), std::string::npos) << error;
}

TEST(Chain, UnknownOptionListsTheSpusOptions) {
  std::string error;
  EXPECT_FALSE(load("print,null", "print.fiel=x", &error));
  EXPECT_NE(error.find("no option 'fiel'"), std::string::npos) << error;
  EXPECT_NE(error.find("file, filter"), std::string::npos) << error;
}

TEST(Chain, BadOptionSyntaxAndPlacesAreNamed) {
  std::string error;
  EXPECT_FALSE(load("print,null", "print-file", &error));
  EXPECT_NE(error.find("'print-file'"), std::string::npos) << error;
  EXPECT_FALSE(load("print,null", "5.file=x", &error));
  EXPECT_NE(error.find("position 5"), std::string::npos) << error;
  EXPECT_FALSE(load("print,null", "passthrough.file=x", &error));
  EXPECT_NE(error.find("not in the chain"), std::string::npos) << error;
}

TEST(Chain, ChainMustEndInATerminalSpu) {
  std::string error;
  EXPECT_FALSE(load("print", "", &error));
  EXPECT_NE(error.find("ends in 'print'"), std::string::npos) << error;
  EXPECT_FALSE(load("null,print", "", &error));
  EXPECT_NE(error.find("must be last"), std::string::npos) << error;
}

TEST(Chain, PrintRefusesAnUnwritableFile) {
  std::string error;
  EXPECT_FALSE(load("print,null", "print.file=/nonexistent/dir/log", &error));
  EXPECT_NE(error.find("/nonexistent/dir/log"), std::string::npos) << error;
}

// A command the stream cannot carry is the program's GL error, not a silent no-op: pack (to
// no server) refuses glDebugMessageInsert, and the next glGetError says
// GL_INVALID_OPERATION, once, before anything else.
TEST(Chain, RefusedCommandsAreTheProgramsGlError) {
  std::string error;
  auto chain = load("pack", "pack.server=null:", &error);
  ASSERT_TRUE(chain) << error;
  const tessera::DispatchTable& t = chain->head_for_thread();
  ASSERT_TRUE(chain->spu(0).refuses(tessera::slot::glDrawArraysIndirect));
  EXPECT_FALSE(chain->spu(0).refuses(tessera::slot::glDrawArrays));
  EXPECT_FALSE(chain->spu(0).refuses(tessera::slot::glDebugMessageInsert));
  EXPECT_EQ(t.glGetError(), 0u);
  t.glDrawArraysIndirect(0x0004, nullptr);
  EXPECT_EQ(t.glGetError(), 0x0502u);
  EXPECT_EQ(t.glGetError(), 0u);
  chain->shutdown();
}

// Sync objects are client handles (spu/pack/sync_objects.h): no server needed, their GL
// errors found on the client, and a fence is signalled once a round trip has come back.
TEST(Chain, SyncObjectsAreClientHandles) {
  std::string error;
  auto chain = load("pack", "pack.server=null:", &error);
  ASSERT_TRUE(chain) << error;
  const tessera::DispatchTable& t = chain->head_for_thread();
  EXPECT_FALSE(chain->spu(0).refuses(tessera::slot::glFenceSync));
  EXPECT_EQ(t.glFenceSync(0, 0), nullptr);  // not GL_SYNC_GPU_COMMANDS_COMPLETE
  EXPECT_EQ(t.glGetError(), 0x0500u);
  EXPECT_EQ(t.glFenceSync(0x9117, 1), nullptr);  // flags must be 0
  EXPECT_EQ(t.glGetError(), 0x0501u);
  GLsync a = t.glFenceSync(0x9117, 0), b = t.glFenceSync(0x9117, 0);
  ASSERT_NE(a, nullptr);
  EXPECT_NE(a, b);
  EXPECT_TRUE(t.glIsSync(a));
  GLint v = 0;
  GLsizei n = -1;
  t.glGetSynciv(a, 0x9112, 1, &n, &v);  // GL_OBJECT_TYPE
  EXPECT_EQ(v, 0x9116);                 // GL_SYNC_FENCE
  EXPECT_EQ(n, 1);
  t.glGetSynciv(a, 0x9114, 1, nullptr, &v);  // GL_SYNC_STATUS: asks, then signalled
  EXPECT_EQ(v, 0x9119);
  EXPECT_EQ(t.glClientWaitSync(b, 0, 0), 0x911Au);  // GL_ALREADY_SIGNALED
  EXPECT_EQ(t.glClientWaitSync(b, 2, 0), 0x911Du);  // an unknown flag: GL_WAIT_FAILED
  EXPECT_EQ(t.glGetError(), 0x0501u);
  t.glWaitSync(a, 0, 5);  // the timeout must be GL_TIMEOUT_IGNORED
  EXPECT_EQ(t.glGetError(), 0x0501u);
  t.glDeleteSync(a);
  EXPECT_FALSE(t.glIsSync(a));
  t.glDeleteSync(a);  // no longer a sync object
  EXPECT_EQ(t.glGetError(), 0x0501u);
  t.glDeleteSync(nullptr);  // ignored
  EXPECT_EQ(t.glGetError(), 0u);
  chain->shutdown();
}

TEST(Options, TypesAreChecked) {
  const tessera::OptionSpec schema[] = {
      {"n", tessera::OptionType::kInt, "3", "a count"},
      {"on", tessera::OptionType::kBool, "false", "a switch"},
      {"mode", tessera::OptionType::kEnum, "a", "a mode", "a|b"},
      {"x", tessera::OptionType::kFloat, "0.5", "a number"},
  };
  tessera::OptionValues v;
  std::string error;
  ASSERT_TRUE(v.parse("t", schema, 4, {{"n", "0x10"}, {"on", "yes"}}, &error)) << error;
  EXPECT_EQ(v.get_int("n"), 16);
  EXPECT_TRUE(v.get_bool("on"));
  EXPECT_EQ(v.get_string("mode"), "a");
  EXPECT_DOUBLE_EQ(v.get_float("x"), 0.5);
  EXPECT_FALSE(v.parse("t", schema, 4, {{"n", "many"}}, &error));
  EXPECT_NE(error.find("expected an integer"), std::string::npos) << error;
  EXPECT_FALSE(v.parse("t", schema, 4, {{"mode", "c"}}, &error));
  EXPECT_NE(error.find("one of a|b"), std::string::npos) << error;
}

}  // namespace
