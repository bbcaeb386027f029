// The codec: every generated command survives encode -> decode -> encode unchanged, and
// malformed command buffers are refused with a message naming what was wrong.

#include <gtest/gtest.h>

#include "codec_test_support.h"
#include "tessera/packer/generated.h"
#include "tessera/spu/chain.h"

namespace tessera::codec_test {
namespace {

TEST(Codec, EveryGenericCommandRoundTrips) {
  RoundTrip rt;
  int n = run_all(rt);
  EXPECT_EQ(n, kRoundTripCases);
  EXPECT_GT(n, 2000);
  for (const std::string& f : rt.failures) ADD_FAILURE() << f;
}

std::vector<std::byte> two_commands() {
  CaptureSink sink;
  packer::Packer pk(sink);
  packer::pack_glClearColor(pk, 0.f, 0.5f, 1.f, 1.f);
  packer::pack_glBegin(pk, 4);
  pk.flush();
  return sink.payloads.at(0);
}

struct Counting {
  DispatchTable table{};
  int clear_color = 0, begin = 0;
  Counting() {
    fill_zero(table);
    table.glClearColor = {[](void* s, GLfloat, GLfloat, GLfloat, GLfloat) {
                            ++static_cast<Counting*>(s)->clear_color;
                          },
                          this};
    table.glBegin = {[](void* s, GLenum) { ++static_cast<Counting*>(s)->begin; }, this};
  }
};

std::string decode_error(const std::vector<std::byte>& p, Counting* c = nullptr) {
  Counting local;
  if (!c) c = &local;
  unpacker::Unpacker u;
  NoReplies r;
  std::string error;
  if (u.decode(p, c->table, r, &error)) return "";
  return error;
}

void set_u32(std::vector<std::byte>& p, std::size_t at, std::uint32_t v) {
  std::memcpy(p.data() + at, &v, 4);
}

TEST(Codec, ValidBufferDecodes) {
  Counting c;
  EXPECT_EQ(decode_error(two_commands(), &c), "");
  EXPECT_EQ(c.clear_color, 1);
  EXPECT_EQ(c.begin, 1);
}

TEST(Codec, ACommandOverTheLimitIsDroppedAndItsNeighboursArrive) {
  // A buffer of 64 bytes: the commands around the dropped one flush it many times.
  CaptureSink sink;
  packer::Packer pk(sink, 64);
  packer::pack_glClearColor(pk, 0.f, 0.5f, 1.f, 1.f);
  unsigned char never_read = 0;
  packer::pack_glBufferData(pk, 0x8892, GLsizeiptr{1} << 31, &never_read, 0x88E4);
  EXPECT_EQ(pk.last_refused(), kCommands[slot::glBufferData].opcode);
  for (int i = 0; i < 20; ++i) packer::pack_glBegin(pk, 4);
  pk.flush();
  EXPECT_GT(sink.payloads.size(), 5u);
  Counting c;
  for (const auto& p : sink.payloads) EXPECT_EQ(decode_error(p, &c), "");
  EXPECT_EQ(c.clear_color, 1);
  EXPECT_EQ(c.begin, 20);
}

TEST(Codec, TruncatedBufferIsRefused) {
  auto p = two_commands();
  p.resize(p.size() - 4);
  Counting c;
  std::string e = decode_error(p, &c);
  EXPECT_NE(e.find("command 1"), std::string::npos) << e;
  EXPECT_EQ(c.clear_color, 1);  // what came before the bad command ran
}

TEST(Codec, WrongLengthIsRefused) {
  auto p = two_commands();
  set_u32(p, 4, 12);
  std::string e = decode_error(p);
  EXPECT_NE(e.find("has length 12"), std::string::npos) << e;
  set_u32(p, 4, 0x7ffffff8);
  e = decode_error(p);
  EXPECT_NE(e.find("has length 2147483640"), std::string::npos) << e;
}

TEST(Codec, ShortCommandIsRefused) {
  auto p = two_commands();
  set_u32(p, 4, 8);  // glClearColor with no operands
  std::string e = decode_error(p);
  EXPECT_NE(e.find("glClearColor: command ends before an operand"), std::string::npos) << e;
}

TEST(Codec, UnknownOpcodeIsRefused) {
  auto p = two_commands();
  set_u32(p, 0, 999999);
  std::string e = decode_error(p);
  EXPECT_NE(e.find("unknown opcode 999999"), std::string::npos) << e;
}

TEST(Codec, UndecodableCommandIsNamed) {
  auto p = two_commands();
  set_u32(p, 0, kCommands[slot::glTexImage2D].opcode);
  std::string e = decode_error(p);
  EXPECT_NE(e.find("glTexImage2D cannot be decoded"), std::string::npos) << e;
}

TEST(Codec, HugeCountsAreRefusedBeforeAnyAllocation) {
  CaptureSink sink;
  packer::Packer pk(sink);
  GLuint names[2] = {1, 2};
  packer::pack_glDeleteTextures(pk, 2, names);
  pk.flush();
  auto p = sink.payloads.at(0);
  // n is the first operand; the array's byte count follows at offset 16.
  set_u32(p, 8, 3);
  std::string e = decode_error(p);
  EXPECT_NE(e.find("glDeleteTextures: array textures declares 8 bytes, its other operands say 12"),
            std::string::npos)
      << e;
  set_u32(p, 8, 0x7fffffff);
  e = decode_error(p);
  EXPECT_NE(e.find("array textures would be larger than the 1073741824-byte limit"),
            std::string::npos)
      << e;
  // A count that agrees with a huge declared size still cannot read past the command.
  set_u32(p, 8, 0x10000000);
  std::uint64_t huge = 0x40000000ull;
  std::memcpy(p.data() + 16, &huge, 8);
  e = decode_error(p);
  EXPECT_NE(e.find("command ends before the end of an array"), std::string::npos) << e;
}

TEST(Codec, UnterminatedStringIsRefused) {
  CaptureSink sink;
  packer::Packer pk(sink);
  packer::pack_glBindAttribLocation(pk, 1, 2, "pos");
  pk.flush();
  auto p = sink.payloads.at(0);
  p[8 + 8 + 8 + 3] = std::byte{'x'};  // the terminating NUL of "pos"
  std::string e = decode_error(p);
  EXPECT_NE(e.find("string name is not terminated"), std::string::npos) << e;
}

TEST(Codec, SyncCommandsAnswerWithTheirRequestId) {
  class Host : public SpuHost {
    void enter() override {}
    void leave() override {}
    std::string process_name() const override { return "test"; }
  } host;
  std::vector<ChainEntry> entries{{"null", {}}};
  std::string error;
  auto chain = Chain::load(entries, TESSERA_SPU_DIR, host, &error);
  ASSERT_TRUE(chain) << error;
  CaptureSink sink;
  packer::Packer pk(sink);
  packer::pack_glGetIntegerv(pk, 42, 0x0BA2 /* GL_VIEWPORT */, nullptr);
  pk.flush();
  unpacker::Unpacker u;
  NoReplies replies;
  ASSERT_TRUE(u.decode(sink.payloads.at(0), chain->head(), replies, &error)) << error;
  ASSERT_EQ(replies.replies.size(), 1u);
  const auto& r = replies.replies[0];
  std::uint64_t id = 0;
  std::memcpy(&id, r.data(), 8);
  EXPECT_EQ(id, 42u);
  packer::ReplyReader rr(std::span<const std::byte>(r).subspan(8), "glGetIntegerv");
  GLint vp[4] = {9, 9, 9, 9};
  rr.output(vp, sizeof vp);
  EXPECT_TRUE(rr.ok());
  EXPECT_EQ(vp[0] + vp[1] + vp[2] + vp[3], 0);
}

TEST(Codec, LargeArraysGoWithoutACopyAndArriveWhole) {
  CaptureSink sink;
  packer::Packer pk(sink, 4096, 1024);
  std::vector<unsigned char> data = pattern(100001);
  packer::pack_glBufferData(pk, 0x8892, static_cast<GLsizeiptr>(data.size()), data.data(), 0x88E4);
  packer::pack_glBegin(pk, 4);
  pk.flush();
  ASSERT_EQ(sink.payloads.size(), 2u);  // the direct array left with its command at once
  struct Seen {
    DispatchTable t{};
    std::vector<unsigned char> got;
  } seen;
  fill_zero(seen.t);
  seen.t.glBufferData = {[](void* s, GLenum, GLsizeiptr n, const void* d, GLenum) {
                           auto* p = static_cast<const unsigned char*>(d);
                           static_cast<Seen*>(s)->got.assign(p, p + n);
                         },
                         &seen};
  unpacker::Unpacker u;
  NoReplies r;
  std::string error;
  ASSERT_TRUE(u.decode(sink.payloads[0], seen.t, r, &error)) << error;
  EXPECT_EQ(seen.got, data);
}

}  // namespace
}  // namespace tessera::codec_test

namespace tessera::codec_test {
namespace {

// A table whose glGetIntegerv reports `bound` for every binding, and that records the
// pointers the protocol decoders hand to GL.
struct Bindings {
  DispatchTable t{};
  GLint bound = 0;
  const void* attrib_pointer = nullptr;
  std::vector<std::string> shader;
  Bindings() {
    fill_zero(t);
    t.glGetIntegerv = {[](void* s, GLenum, GLint* v) { v[0] = static_cast<Bindings*>(s)->bound; },
                       this};
    t.glVertexAttribPointer = {[](void* s, GLuint, GLint, GLenum, GLboolean, GLsizei,
                                  const void* p) { static_cast<Bindings*>(s)->attrib_pointer = p; },
                               this};
    t.glShaderSource = {[](void* s, GLuint, GLsizei n, const GLchar* const* str, const GLint*) {
                          for (GLsizei i = 0; i < n; ++i)
                            static_cast<Bindings*>(s)->shader.push_back(str[i]);
                        },
                        this};
  }
  // A malformed stream's error, or "" (GL errors the stream raised are in gl_errors()).
  std::string decode(const std::vector<std::byte>& p) {
    std::string error;
    return u.decode(p, t, replies, &error) ? "" : error;
  }
  // The GL errors decoded commands raised without GL, and why, since the last call.
  std::string gl_errors() {
    std::string all;
    for (const std::string& m : u.stream_errors().messages) all += m + "\n";
    u.stream_errors().messages.clear();
    return all;
  }
  unpacker::Unpacker u;
  NoReplies replies;
};

std::vector<std::byte> packed(void (*fn)(packer::Packer&)) {
  CaptureSink sink;
  packer::Packer pk(sink);
  fn(pk);
  pk.flush();
  return sink.payloads.at(0);
}

TEST(ProtocolDecoders, OffsetsNeedABoundBuffer) {
  auto p = packed([](packer::Packer& pk) {
    packer::pack_crVertexAttribPointerOffset(pk, 1, 3, 0x1406, 0, 12, 64);
  });
  Bindings b;
  // Not a malformed stream: GL's error, and the pointer is never set.
  EXPECT_EQ(b.decode(p), "");
  std::string e = b.gl_errors();
  EXPECT_NE(e.find("no buffer object is bound on the server"), std::string::npos) << e;
  EXPECT_EQ(b.attrib_pointer, nullptr);
  EXPECT_EQ(b.u.stream_errors().pending, std::vector<std::uint32_t>{0x0502});
  b.bound = 7;
  EXPECT_EQ(b.decode(p), "");
  EXPECT_EQ(b.attrib_pointer, reinterpret_cast<const void*>(64));
  auto neg = packed([](packer::Packer& pk) {
    packer::pack_crVertexAttribPointerOffset(pk, 1, 3, 0x1406, 0, 12, -8);
  });
  EXPECT_EQ(b.decode(neg), "");
  e = b.gl_errors();
  EXPECT_NE(e.find("negative buffer offset -8"), std::string::npos) << e;
  EXPECT_EQ(b.u.stream_errors().pending, (std::vector<std::uint32_t>{0x0502, 0x0501}));
}

TEST(ProtocolDecoders, GetErrorAnswersTheStreamsErrorsFirst) {
  Bindings b;
  b.t.glGetError = {[](void*) -> GLenum { return 0x0500; }, nullptr};  // GL's own error
  EXPECT_EQ(b.decode(packed([](packer::Packer& pk) {
    packer::pack_crVertexAttribPointerOffset(pk, 1, 3, 0x1406, 0, 12, 64);
  })),
            "");
  auto get_error = packed([](packer::Packer& pk) { packer::pack_glGetError(pk, 9); });
  auto answer = [&] {
    b.replies.replies.clear();
    EXPECT_EQ(b.decode(get_error), "");
    EXPECT_EQ(b.replies.replies.size(), 1u);
    std::uint64_t cell = 0;
    std::memcpy(&cell, b.replies.replies.at(0).data() + 8, 8);
    return cell;
  };
  EXPECT_EQ(answer(), 0x0502u);  // GL_INVALID_OPERATION, the stream's
  EXPECT_EQ(answer(), 0x0500u);  // then GL's
}

TEST(ProtocolDecoders, DrawsWithoutIndicesAreAnErrorNotADrop) {
  // What VTK's draws became when the client lost track of the element buffer its vertex
  // array object holds: indices as a NULL pointer, with the right size.
  auto p = packed([](packer::Packer& pk) {
    packer::pack_crDrawElementsData(pk, 4, 324, 0x1405, 1296, nullptr);
  });
  Bindings b;
  bool drew = false;
  b.t.glDrawElements = {
      [](void* d, GLenum, GLsizei, GLenum, const void*) { *static_cast<bool*>(d) = true; }, &drew};
  EXPECT_EQ(b.decode(p), "");
  std::string e = b.gl_errors();
  EXPECT_NE(e.find("no indices"), std::string::npos) << e;
  EXPECT_FALSE(drew);
}

TEST(ProtocolDecoders, IndicesMustMatchTheirCount) {
  auto p = packed([](packer::Packer& pk) {
    static const GLushort idx[3] = {0, 1, 2};
    packer::pack_crDrawElementsData(pk, 4, 3, 0x1403, 4, idx);  // says 4 bytes, needs 6
  });
  Bindings b;
  std::string e = b.decode(p);
  EXPECT_NE(e.find("indices hold 4 bytes, count and type say 6"), std::string::npos) << e;
}

TEST(ProtocolDecoders, ShaderSourceStringsAreCheckedAndSplit) {
  Bindings b;
  auto good = packed([](packer::Packer& pk) {
    static const char joined[] = "void main()\0{ }\0";
    packer::pack_crShaderSource(pk, 5, 2, sizeof joined - 1, joined);
  });
  EXPECT_EQ(b.decode(good), "");
  EXPECT_EQ(b.shader, (std::vector<std::string>{"void main()", "{ }"}));
  auto bad = packed([](packer::Packer& pk) {
    static const char joined[] = "abc";  // count 2, one unterminated string
    packer::pack_crShaderSource(pk, 5, 2, 3, joined);
  });
  std::string e = b.decode(bad);
  EXPECT_NE(e.find("string 0 is not terminated"), std::string::npos) << e;
}

TEST(ProtocolDecoders, DrawsFromClientArraysAreSkippedNotRead) {
  // The peer enabled the vertex array and draws: with no buffer object behind the array the
  // server's GL would read its own memory at the array's address.
  auto p = packed([](packer::Packer& pk) { packer::pack_glDrawArrays(pk, 4, 0, 3); });
  Bindings b;
  bool drew = false;
  b.t.glIsEnabled = {[](void*, GLenum cap) -> GLboolean { return cap == 0x8074; }, &b};
  b.t.glDrawArrays = {[](void* d, GLenum, GLint, GLsizei) { *static_cast<bool*>(d) = true; },
                      &drew};
  EXPECT_EQ(b.decode(p), "");  // GL's error: the program goes on
  std::string e = b.gl_errors();
  EXPECT_NE(e.find("the vertex array is enabled but not in a buffer object"), std::string::npos)
      << e;
  EXPECT_FALSE(drew);
  b.bound = 3;  // now every binding query answers a buffer
  EXPECT_EQ(b.decode(p), "");
  EXPECT_TRUE(drew);
}

}  // namespace
}  // namespace tessera::codec_test
