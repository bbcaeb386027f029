// The perf SPU in-process: its rules (categories, primitives, vertices) and the rows it writes
// for calls made through a real chain (perf in front of null, or of a stand-in SPU).

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "perf_core.h"
#include "tessera/spu/chain.h"

namespace {

using namespace tessera;

class TestHost : public SpuHost {
 public:
  void enter() override {}
  void leave() override {}
  std::string process_name() const override { return "perf_test"; }
  bool client_connection(ConnectionCounters* out) const override {
    if (!client) return false;
    *out = *client;
    return true;
  }
  int chain_number() const override { return number; }
  bool probe() const override { return probing; }
  const ConnectionCounters* client = nullptr;
  int number = 0;
  bool probing = false;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string l; std::getline(s, l);) out.push_back(l);
  return out;
}

std::string temp_file(const std::string& name) {
  std::string p = testing::TempDir() + "/" + name;
  std::remove(p.c_str());
  return p;
}

std::unique_ptr<Chain> load(TestHost& host, const std::string& chain, const std::string& options,
                            std::string* error) {
  std::vector<ChainEntry> entries;
  if (!parse_chain_spec(chain, options, &entries, error)) return nullptr;
  return Chain::load(entries, TESSERA_SPU_DIR, host, error);
}

// "name":value is in the JSON row.
bool has_counter(const std::string& row, const std::string& name, unsigned long long value) {
  return row.find("\"" + name + "\":" + std::to_string(value) + ",") != std::string::npos ||
         row.find("\"" + name + "\":" + std::to_string(value) + "}") != std::string::npos;
}
bool has_name(const std::string& row, const std::string& name) {
  return row.find("\"" + name + "\":") != std::string::npos;
}

perf::Category category(const char* name) {
  int slot = find_command(name);
  EXPECT_GE(slot, 0) << name;
  if (slot < 0) return perf::kCategoryCount;
  return perf::category_of(kCommands[slot].name, kCommands[slot].flags, kCommands[slot].category);
}

}  // namespace

TEST(PerfRules, CategoriesFollowTheDocumentedRule) {
  using namespace tessera::perf;
  struct Case {
    const char* name;
    Category want;
  } cases[] = {
      {"glVertex3f", kGeometry},
      {"glColor4ub", kGeometry},
      {"glTexCoord2f", kGeometry},
      {"glMultiTexCoord2f", kGeometry},
      {"glVertexAttrib4f", kGeometry},
      {"glVertexAttribI4i", kGeometry},
      {"glVertexPointer", kGeometry},
      {"glDrawArrays", kGeometry},
      {"glDrawElementsInstanced", kGeometry},
      {"glMultiDrawArrays", kGeometry},
      {"glIndexub", kGeometry},
      {"glEdgeFlag", kGeometry},
      {"glRectf", kGeometry},
      {"glBegin", kGeometry},
      {"glEnd", kGeometry},
      {"crDrawElementsOffset", kGeometry},
      {"glColorMask", kState},
      {"glColorMaterial", kState},
      {"glDrawBuffer", kState},
      {"glEnable", kState},
      {"glBindFramebuffer", kState},
      {"glClearBufferfv", kState},
      {"glVertexAttribDivisor", kState},
      {"glUseProgram", kState},
      {"glTexImage2D", kTexture},
      {"glTexImage3D", kTexture},
      {"glBindTexture", kTexture},
      {"glActiveTexture", kTexture},
      {"glGenerateMipmap", kTexture},
      {"glBindSampler", kTexture},
      {"glBufferData", kBuffer},
      {"glBindBuffer", kBuffer},
      {"glClearBufferData", kBuffer},
      {"glMapBufferRange", kBuffer},
      {"glGetIntegerv", kQuery},
      {"glIsEnabled", kQuery},
      {"glBeginQuery", kQuery},
      {"glReadPixels", kQuery},
      {"glGetError", kQuery},
      {"glNewList", kDisplayList},
      {"glCallLists", kDisplayList},
      {"glGenLists", kDisplayList},
      {"glIsList", kDisplayList},
      {"glListBase", kDisplayList},
      {"glFinish", kSync},
      {"glFlush", kSync},
      {"glFenceSync", kSync},
      {"glBarrierExecCR", kSync},
      {"glSemaphorePCR", kSync},
      {"glMemoryBarrier", kSync},
      {"glXSwapBuffers", kWindow},
      {"glXMakeCurrent", kWindow},
      {"crSwapBuffers", kWindow},
      {"crWindowCreate", kWindow},
  };
  for (const Case& c : cases)
    EXPECT_STREQ(category_name(category(c.name)), category_name(c.want)) << c.name;
}

TEST(PerfRules, PrimitivesPerMode) {
  using tessera::perf::primitives;
  EXPECT_EQ(primitives(0x0, 5), 5u);  // points
  EXPECT_EQ(primitives(0x1, 5), 2u);  // lines
  EXPECT_EQ(primitives(0x2, 5), 5u);  // line loop
  EXPECT_EQ(primitives(0x2, 1), 0u);
  EXPECT_EQ(primitives(0x3, 5), 4u);   // line strip
  EXPECT_EQ(primitives(0x4, 7), 2u);   // triangles
  EXPECT_EQ(primitives(0x5, 6), 4u);   // triangle strip
  EXPECT_EQ(primitives(0x6, 2), 0u);   // triangle fan
  EXPECT_EQ(primitives(0x7, 9), 2u);   // quads
  EXPECT_EQ(primitives(0x8, 8), 3u);   // quad strip
  EXPECT_EQ(primitives(0x9, 7), 1u);   // polygon
  EXPECT_EQ(primitives(0xC, 12), 2u);  // triangles adjacency
  EXPECT_EQ(primitives(0xE, 12), 0u);  // patches: the patch size is state
}

TEST(PerfRules, VertexRoles) {
  using tessera::perf::vertex_role;
  using tessera::perf::VertexRole;
  EXPECT_EQ(vertex_role("glVertex3f"), VertexRole::kVertex);
  EXPECT_EQ(vertex_role("glVertexP2ui"), VertexRole::kVertex);
  EXPECT_EQ(vertex_role("glArrayElement"), VertexRole::kVertex);
  EXPECT_EQ(vertex_role("glVertexAttrib4fv"), VertexRole::kAttrib);
  EXPECT_EQ(vertex_role("glVertexAttribI2i"), VertexRole::kAttrib);
  EXPECT_EQ(vertex_role("glVertexPointer"), VertexRole::kNone);
  EXPECT_EQ(vertex_role("glVertexAttribPointer"), VertexRole::kNone);
  EXPECT_EQ(vertex_role("glColor3f"), VertexRole::kNone);
}

TEST(PerfSpu, CountsAFrameExactly) {
  TestHost host;
  std::string file = temp_file("perf_frame.jsonl"), error;
  auto chain = load(host, "perf,null", "perf.file=" + file + ";perf.token=t1", &error);
  ASSERT_TRUE(chain) << error;
  const DispatchTable& t = chain->head();
  t.glBegin(0x0004);  // GL_TRIANGLES
  for (int i = 0; i < 7; ++i) t.glVertex3f(0, 0, 0);
  t.glEnd();
  t.glBegin(0x0007);  // GL_QUADS: glVertexAttrib with index 0 provokes, index 1 does not
  for (int i = 0; i < 8; ++i) t.glVertexAttrib2f(0, 1, 1);
  t.glVertexAttrib2f(1, 1, 1);
  t.glEnd();
  t.glDrawArrays(0x0005, 0, 6);                              // strip: 4 triangles
  t.glDrawElements(0x0001, 10, 0x1403, nullptr);             // lines: 5
  t.glDrawArraysInstanced(0x0004, 0, 3, 5);                  // 15 vertices, 5 triangles
  t.glDrawElementsInstanced(0x0000, 4, 0x1405, nullptr, 2);  // 8 points
  std::vector<unsigned char> img(4 * 5 * 6 * 7);
  t.glTexImage1D(0x0DE0, 0, 0x1908, 8, 0, 0x1908, 0x1401, img.data());         // 32 bytes
  t.glTexImage2D(0x0DE1, 0, 0x1907, 5, 3, 0, 0x1907, 0x1401, img.data());      // 45
  t.glTexImage2D(0x0DE1, 0, 0x1907, 64, 64, 0, 0x1907, 0x1401, nullptr);       // allocates only
  t.glTexImage3D(0x806F, 0, 0x1908, 4, 5, 6, 0, 0x1908, 0x1406, img.data());   // 4*5*6*16
  t.glTexSubImage2D(0x0DE1, 0, 0, 0, 2, 2, 0x1908, 0x1401, img.data());        // 16
  t.glTexSubImage3D(0x806F, 0, 0, 0, 0, 1, 2, 3, 0x1907, 0x1401, img.data());  // 18
  t.glBufferData(0x8892, 100, nullptr, 0x88E4);
  t.glBufferSubData(0x8892, 0, 40, img.data());
  t.glBufferData(0x8892, 24, img.data(), 0x88E4);
  t.glXSwapBuffers(nullptr, 0);
  chain->shutdown();

  std::vector<std::string> rows = lines(slurp(file));
  ASSERT_EQ(rows.size(), 2u) << slurp(file);
  const std::string& r = rows[0];
  EXPECT_NE(r.find("\"schema\":\"tessera-perf\",\"version\":1,"), std::string::npos) << r;
  EXPECT_NE(r.find("\"side\":\"app\",\"server\":\"app\",\"token\":\"t1\""), std::string::npos);
  EXPECT_NE(r.find("\"frame\":0,\"trigger\":\"swap\""), std::string::npos) << r;
  EXPECT_TRUE(has_counter(r, "frames", 1)) << r;
  EXPECT_TRUE(has_counter(r, "vertices.immediate.GL_TRIANGLES", 7)) << r;
  EXPECT_TRUE(has_counter(r, "primitives.immediate.GL_TRIANGLES", 2)) << r;
  EXPECT_TRUE(has_counter(r, "vertices.immediate.GL_QUADS", 8)) << r;
  EXPECT_TRUE(has_counter(r, "primitives.immediate.GL_QUADS", 2)) << r;
  EXPECT_TRUE(has_counter(r, "vertices.arrays.GL_TRIANGLE_STRIP", 6)) << r;
  EXPECT_TRUE(has_counter(r, "primitives.arrays.GL_TRIANGLE_STRIP", 4)) << r;
  EXPECT_TRUE(has_counter(r, "vertices.indexed.GL_LINES", 10)) << r;
  EXPECT_TRUE(has_counter(r, "primitives.indexed.GL_LINES", 5)) << r;
  EXPECT_TRUE(has_counter(r, "vertices.instanced.GL_TRIANGLES", 15)) << r;
  EXPECT_TRUE(has_counter(r, "primitives.instanced.GL_TRIANGLES", 5)) << r;
  EXPECT_TRUE(has_counter(r, "vertices.instanced.GL_POINTS", 8)) << r;
  EXPECT_TRUE(has_counter(r, "vertices.total", 7 + 8 + 6 + 10 + 15 + 8)) << r;
  EXPECT_TRUE(has_counter(r, "texture.bytes.image.1d", 32)) << r;
  EXPECT_TRUE(has_counter(r, "texture.bytes.image.2d", 45)) << r;
  EXPECT_TRUE(has_counter(r, "texture.bytes.image.3d", 4 * 5 * 6 * 16)) << r;
  EXPECT_TRUE(has_counter(r, "texture.bytes.subimage.2d", 16)) << r;
  EXPECT_TRUE(has_counter(r, "texture.bytes.subimage.3d", 18)) << r;
  EXPECT_FALSE(has_name(r, "texture.bytes.subimage.1d")) << r;
  EXPECT_TRUE(has_counter(r, "buffer.bytes.allocated", 124)) << r;
  EXPECT_TRUE(has_counter(r, "buffer.bytes.data", 24)) << r;
  EXPECT_TRUE(has_counter(r, "buffer.bytes.subdata", 40)) << r;
  EXPECT_TRUE(has_counter(r, "calls.command.glVertex3f", 7)) << r;
  EXPECT_TRUE(has_counter(r, "calls.command.glVertexAttrib2f", 9)) << r;
  EXPECT_TRUE(has_counter(r, "calls.command.glTexImage2D", 2)) << r;
  EXPECT_TRUE(has_counter(r, "calls.category.window", 1)) << r;
  EXPECT_TRUE(has_counter(r, "calls.category.texture", 6)) << r;
  EXPECT_TRUE(has_counter(r, "calls.category.buffer", 3)) << r;
  EXPECT_TRUE(has_counter(r, "calls.total", 1 + 7 + 1 + 1 + 9 + 1 + 4 + 6 + 3 + 1)) << r;
  EXPECT_FALSE(has_name(r, "net.bytes.in.wire")) << "no connection behind null: " << r;
  // The exit row has the totals: here the same frame again.
  const std::string& e = rows[1];
  EXPECT_NE(e.find("\"frame\":1,\"trigger\":\"exit\""), std::string::npos) << e;
  EXPECT_TRUE(has_counter(e, "vertices.immediate.GL_TRIANGLES", 7)) << e;
  EXPECT_TRUE(has_counter(e, "texture.bytes.image.3d", 4 * 5 * 6 * 16)) << e;
}

TEST(PerfSpu, DisplayListsRecordWhatTheyDraw) {
  TestHost host;
  std::string file = temp_file("perf_lists.jsonl"), error;
  auto chain = load(host, "perf,null", "perf.file=" + file + ";perf.every=0", &error);
  ASSERT_TRUE(chain) << error;
  const DispatchTable& t = chain->head();
  t.glNewList(10, 0x1300);  // GL_COMPILE: recorded, not drawn
  t.glBegin(0x0004);
  for (int i = 0; i < 3; ++i) t.glVertex2f(0, 0);
  t.glEnd();
  t.glEndList();
  t.glNewList(11, 0x1301);  // GL_COMPILE_AND_EXECUTE: drawn now, and list 10 nested in it
  t.glDrawArrays(0x0000, 0, 5);
  t.glCallList(10);
  t.glEndList();
  t.glChromiumParameteriCR(0x8AFF, 0);  // GL_PERF_DUMP_COUNTERS_CR
  t.glCallList(11);
  const unsigned short ids[3] = {0, 1, 0};
  t.glListBase(10);
  t.glCallLists(3, 0x1403, ids);  // 10, 11, 10
  t.glCallList(99);               // never defined: called, draws nothing
  t.glDeleteLists(10, 2);
  t.glCallList(10);
  t.glChromiumParameteriCR(0x8AFF, 0);
  chain->shutdown();

  std::vector<std::string> rows = lines(slurp(file));
  ASSERT_EQ(rows.size(), 3u) << slurp(file);
  const std::string& a = rows[0];
  EXPECT_NE(a.find("\"trigger\":\"request\""), std::string::npos) << a;
  EXPECT_TRUE(has_counter(a, "lists.defined", 2)) << a;
  EXPECT_TRUE(has_counter(a, "vertices.compiled.GL_TRIANGLES", 3)) << a;
  EXPECT_FALSE(has_name(a, "vertices.immediate.GL_TRIANGLES")) << a;
  EXPECT_TRUE(has_counter(a, "vertices.arrays.GL_POINTS", 5)) << a;
  // Compile-and-execute ran glCallList(10): drawn, and counted as a call.
  EXPECT_TRUE(has_counter(a, "lists.called", 1)) << a;
  EXPECT_TRUE(has_counter(a, "vertices.list.GL_TRIANGLES", 3)) << a;
  const std::string& b = rows[1];
  EXPECT_TRUE(has_counter(b, "lists.called", 1 + 3 + 1 + 1)) << b;
  // 11 (5 points, 3 triangle vertices) twice, 10 (3) twice; nothing after the delete.
  EXPECT_TRUE(has_counter(b, "vertices.list.GL_POINTS", 10)) << b;
  EXPECT_TRUE(has_counter(b, "vertices.list.GL_TRIANGLES", 12)) << b;
  EXPECT_TRUE(has_counter(b, "primitives.list.GL_TRIANGLES", 4)) << b;
  EXPECT_FALSE(has_name(b, "lists.defined")) << b;
  const std::string& e = rows[2];
  EXPECT_NE(e.find("\"trigger\":\"exit\""), std::string::npos) << e;
  EXPECT_TRUE(has_counter(e, "lists.called", 7)) << e;
  // glNewList 2, glEndList 2, glCallList 4, glListBase, glCallLists, glDeleteLists.
  EXPECT_TRUE(has_counter(e, "calls.category.display_list", 2 + 2 + 4 + 1 + 1 + 1)) << e;
}

TEST(PerfSpu, TriggersAndRequestsFromTheProgram) {
  TestHost host;
  std::string file = temp_file("perf_triggers.jsonl"), error;
  auto chain =
      load(host, "perf,null", "perf.file=" + file + ";perf.every=2;perf.on_flush=true", &error);
  ASSERT_TRUE(chain) << error;
  const DispatchTable& t = chain->head();
  for (int i = 0; i < 4; ++i) t.glXSwapBuffers(nullptr, 0);  // rows at swaps 2 and 4
  t.glFlush();                                               // a flush row
  t.glFinish();                                              // not asked for
  const char token[] = "from-program";
  t.glChromiumParametervCR(0x8B00, 0x1401, sizeof token, token);  // GL_PERF_SET_TOKEN_CR
  t.glChromiumParameteriCR(0x8B01, 1);                            // every swap from now
  t.glChromiumParameteriCR(0x8B02, 1);                            // and at glFinish
  t.glChromiumParameteriCR(0x8B03, 0);                            // not at glFlush
  t.glXSwapBuffers(nullptr, 0);
  t.glFinish();
  t.glFlush();
  chain->shutdown();

  std::vector<std::string> rows = lines(slurp(file));
  ASSERT_EQ(rows.size(), 6u) << slurp(file);
  EXPECT_NE(rows[0].find("\"frame\":1,\"trigger\":\"swap\""), std::string::npos) << rows[0];
  EXPECT_TRUE(has_counter(rows[0], "frames", 2)) << rows[0];
  EXPECT_NE(rows[1].find("\"frame\":3,\"trigger\":\"swap\""), std::string::npos) << rows[1];
  EXPECT_NE(rows[2].find("\"frame\":4,\"trigger\":\"flush\""), std::string::npos) << rows[2];
  EXPECT_TRUE(has_counter(rows[2], "frames", 0)) << rows[2];
  EXPECT_NE(rows[3].find("\"token\":\"from-program\""), std::string::npos) << rows[3];
  EXPECT_NE(rows[3].find("\"frame\":4,\"trigger\":\"swap\""), std::string::npos) << rows[3];
  EXPECT_TRUE(has_counter(rows[3], "calls.command.glChromiumParameteriCR", 3)) << rows[3];
  EXPECT_NE(rows[4].find("\"frame\":5,\"trigger\":\"finish\""), std::string::npos) << rows[4];
  EXPECT_NE(rows[5].find("\"frame\":5,\"trigger\":\"exit\""), std::string::npos) << rows[5];
  EXPECT_TRUE(has_counter(rows[5], "frames", 5)) << rows[5];
  EXPECT_TRUE(has_counter(rows[5], "calls.command.glFlush", 2)) << rows[5];
}

TEST(PerfSpu, CsvIsOneLinePerCounter) {
  TestHost host;
  std::string file = temp_file("perf.csv"), error;
  auto chain =
      load(host, "perf,null", "perf.file=" + file + ";perf.format=csv;perf.token=a,b", &error);
  ASSERT_TRUE(chain) << error;
  chain->head().glDrawArrays(0x0004, 0, 9);
  chain->head().glXSwapBuffers(nullptr, 0);
  chain->shutdown();
  std::vector<std::string> l = lines(slurp(file));
  ASSERT_GE(l.size(), 4u);
  EXPECT_EQ(l[0],
            "version,time,host,pid,rank,side,server,token,instance,position,peers,frame,trigger,"
            "counter,value");
  int swap_rows = 0, exit_rows = 0;
  for (const std::string& s : l) {
    if (s.find(",\"a,b\",") == std::string::npos) continue;  // quoted: it has a comma
    if (s.find(",0,swap,vertices.arrays.GL_TRIANGLES,9") != std::string::npos) ++swap_rows;
    if (s.find(",1,exit,primitives.arrays.GL_TRIANGLES,3") != std::string::npos) ++exit_rows;
  }
  EXPECT_EQ(swap_rows, 1) << slurp(file);
  EXPECT_EQ(exit_rows, 1) << slurp(file);
}

namespace {

// Stands in for pack: a connection whose counters the test moves.
class FakeSender : public Spu {
 public:
  explicit FakeSender(ConnectionCounters* c) : c_(c) { fill_zero(table); }
  void connections(std::vector<ConnectionCounters>* out) const override { out->push_back(*c_); }

 private:
  ConnectionCounters* c_;
};

}  // namespace

TEST(PerfSpu, BytesPerConnectionAreDifferencesFromTheStart) {
  SpuModule module;
  std::string error;
  ASSERT_TRUE(load_spu_module(TESSERA_SPU_DIR, "perf", &module, &error)) << error;
  std::string file = temp_file("perf_net.jsonl");
  ConnectionCounters c{"tcp://10.0.0.1:7000", 2, 2, 500, 400, 300, 300};  // the handshake
  FakeSender sender(&c);
  const Spu* downstream[] = {&sender};
  TestHost host;
  OptionValues values;
  ASSERT_TRUE(values.parse("perf", module.descriptor->options, module.descriptor->option_count,
                           {{"file", file}}, &error))
      << error;
  SpuArgs args{sender.table, values, host, 0, downstream};
  std::unique_ptr<Spu> perf = module.descriptor->create(args, &error);
  ASSERT_TRUE(perf) << error;
  c.messages_sent += 3;
  c.bytes_sent_raw += 3000;
  c.bytes_sent_wire += 1000;
  c.messages_received += 1;
  c.bytes_received_raw += 40;
  c.bytes_received_wire += 40;
  perf->table.glXSwapBuffers(nullptr, 0);
  c.messages_sent += 1;
  c.bytes_sent_raw += 100;
  c.bytes_sent_wire += 100;
  perf->table.glXSwapBuffers(nullptr, 0);
  perf->shutdown();

  std::vector<std::string> rows = lines(slurp(file));
  ASSERT_EQ(rows.size(), 3u) << slurp(file);
  EXPECT_NE(rows[0].find("\"peers\":[\"tcp://10.0.0.1:7000\"]"), std::string::npos) << rows[0];
  EXPECT_TRUE(has_counter(rows[0], "net.bytes.out.raw", 3000)) << rows[0];
  EXPECT_TRUE(has_counter(rows[0], "net.bytes.out.wire", 1000)) << rows[0];
  EXPECT_TRUE(has_counter(rows[0], "net.bytes.in.wire", 40)) << rows[0];
  EXPECT_TRUE(has_counter(rows[0], "net.messages.out", 3)) << rows[0];
  EXPECT_TRUE(has_counter(rows[0], "round_trips", 1)) << rows[0];
  EXPECT_TRUE(has_counter(rows[1], "net.bytes.out.wire", 100)) << rows[1];
  EXPECT_FALSE(has_name(rows[1], "net.bytes.in.wire")) << rows[1];
  EXPECT_FALSE(has_name(rows[1], "round_trips")) << rows[1];
  EXPECT_TRUE(has_counter(rows[2], "net.bytes.out.wire", 1100)) << rows[2];
  EXPECT_TRUE(has_counter(rows[2], "net.bytes.out.raw", 3100)) << rows[2];
}

TEST(PerfSpu, ServerSideRowsNameTheServerAndItsClient) {
  ConnectionCounters client{"tcp://127.0.0.1:5555", 1, 3, 50, 50, 900, 900};
  TestHost host;
  host.client = &client;
  host.number = 3;
  std::string dir = testing::TempDir(), error;
  std::string file = temp_file("perf_server_3.jsonl");
  auto chain =
      load(host, "perf,null", "perf.file=" + dir + "/perf_server_{instance}.jsonl", &error);
  ASSERT_TRUE(chain) << error;
  chain->head().crSwapBuffers(1, 0);
  chain->shutdown();
  std::vector<std::string> rows = lines(slurp(file));
  ASSERT_EQ(rows.size(), 2u) << "in " << file;
  EXPECT_NE(rows[0].find("\"side\":\"server\",\"server\":\"perf_test\""), std::string::npos)
      << rows[0];
  EXPECT_NE(rows[0].find("\"instance\":3"), std::string::npos) << rows[0];
  EXPECT_NE(rows[0].find("\"peers\":[\"tcp://127.0.0.1:5555\"]"), std::string::npos) << rows[0];
  EXPECT_TRUE(has_counter(rows[0], "calls.category.window", 1)) << rows[0];
}

TEST(PerfSpu, AProbeChainWritesNothing) {
  TestHost host;
  host.probing = true;
  std::string file = temp_file("perf_probe.jsonl"), error;
  auto chain = load(host, "perf,null", "perf.file=" + file, &error);
  ASSERT_TRUE(chain) << error;
  chain->head().glXSwapBuffers(nullptr, 0);
  chain->shutdown();
  EXPECT_FALSE(std::ifstream(file).good());
}

TEST(PerfSpu, BadSettingsAreRefusedByName) {
  TestHost host;
  std::string error;
  EXPECT_FALSE(load(host, "perf,null", "perf.every=-2", &error));
  EXPECT_NE(error.find("every=-2"), std::string::npos) << error;
  EXPECT_FALSE(load(host, "perf,null", "perf.file=/nonexistent/dir/x.jsonl", &error));
  EXPECT_NE(error.find("/nonexistent/dir/x.jsonl"), std::string::npos) << error;
  EXPECT_FALSE(load(host, "perf,null", "perf.format=xml", &error));
  EXPECT_NE(error.find("format"), std::string::npos) << error;
}
