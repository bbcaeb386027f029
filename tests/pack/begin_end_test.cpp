#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "begin_end.h"

namespace tessera::pack {
namespace {

constexpr GLenum kPOINTS = 0x0000, kCOMPILE = 0x1300, kCOMPILE_AND_EXECUTE = 0x1301;
constexpr std::uint32_t kINVALID_OPERATION = 0x0502;

// The calls that get through the guard, by name.
struct Recorder {
  std::vector<std::string> calls;
  DispatchTable table{};
  Recorder() {
    table.glBegin = {[](void* s, GLenum) { log(s, "glBegin"); }, this};
    table.glEnd = {[](void* s) { log(s, "glEnd"); }, this};
    table.glNewList = {[](void* s, GLuint, GLenum) { log(s, "glNewList"); }, this};
    table.glEndList = {[](void* s) { log(s, "glEndList"); }, this};
    table.glCallList = {[](void* s, GLuint) { log(s, "glCallList"); }, this};
    table.glVertex3f = {[](void* s, GLfloat, GLfloat, GLfloat) { log(s, "glVertex3f"); }, this};
    table.glColor4ub = {[](void* s, GLubyte, GLubyte, GLubyte, GLubyte) { log(s, "glColor4ub"); },
                        this};
    table.glMaterialfv = {[](void* s, GLenum, GLenum, const GLfloat*) { log(s, "glMaterialfv"); },
                          this};
    table.glArrayElement = {[](void* s, GLint) { log(s, "glArrayElement"); }, this};
    table.glAlphaFunc = {[](void* s, GLenum, GLfloat) { log(s, "glAlphaFunc"); }, this};
    table.glVertexPointer = {
        [](void* s, GLint, GLenum, GLsizei, const void*) { log(s, "glVertexPointer"); }, this};
    table.glColorMaterial = {[](void* s, GLenum, GLenum) { log(s, "glColorMaterial"); }, this};
    table.glPixelStorei = {[](void* s, GLenum, GLint) { log(s, "glPixelStorei"); }, this};
    table.glGetString = {[](void* s, GLenum) -> const GLubyte* {
                           log(s, "glGetString");
                           return reinterpret_cast<const GLubyte*>("4.5");
                         },
                         this};
  }
  static void log(void* s, const char* name) { static_cast<Recorder*>(s)->calls.push_back(name); }
};

struct Guarded : ::testing::Test {
  Recorder recorder;
  DispatchTable table = recorder.table;
  Refuser errors{"test"};
  BeginEndGuard guard;
  void SetUp() override { guard.install(table, &errors); }
};

TEST_F(Guarded, OutsideAPrimitiveEverythingPasses) {
  table.glAlphaFunc(0x0204, 0.5f);
  table.glVertexPointer(3, 0x1406, 0, nullptr);
  EXPECT_NE(table.glGetString(0x1F02), nullptr);
  EXPECT_EQ(recorder.calls,
            (std::vector<std::string>{"glAlphaFunc", "glVertexPointer", "glGetString"}));
  EXPECT_EQ(errors.take_gl_error(), 0u);
}

TEST_F(Guarded, InsideAPrimitiveOnlyVertexCommandsPass) {
  table.glBegin(kPOINTS);
  table.glColor4ub(1, 2, 3, 4);
  table.glMaterialfv(0x0404, 0x1200, nullptr);
  table.glArrayElement(0);
  table.glVertex3f(0, 0, 0);
  EXPECT_EQ(errors.take_gl_error(), 0u);
  table.glAlphaFunc(0x0204, 0.5f);
  EXPECT_EQ(errors.take_gl_error(), kINVALID_OPERATION);
  table.glColorMaterial(0x0404, 0x1200);  // a Color* name, but not a vertex attribute
  table.glVertexPointer(3, 0x1406, 0, nullptr);
  table.glPixelStorei(0x0CF5, 1);
  EXPECT_EQ(table.glGetString(0x1F02), nullptr);
  table.glBegin(kPOINTS);
  table.glNewList(1, kCOMPILE);
  EXPECT_EQ(errors.take_gl_error(), kINVALID_OPERATION);
  table.glEnd();
  table.glAlphaFunc(0x0204, 0.5f);
  EXPECT_EQ(recorder.calls,
            (std::vector<std::string>{"glBegin", "glColor4ub", "glMaterialfv", "glArrayElement",
                                      "glVertex3f", "glEnd", "glAlphaFunc"}));
  EXPECT_EQ(errors.take_gl_error(), 0u);
}

TEST_F(Guarded, ACompiledPrimitiveIsTheServersToJudge) {
  table.glNewList(1, kCOMPILE);
  table.glBegin(kPOINTS);
  table.glAlphaFunc(0x0204, 0.5f);               // compiled: the error comes when the list runs
  table.glVertexPointer(3, 0x1406, 0, nullptr);  // runs now, outside any primitive
  table.glEnd();
  table.glEndList();
  EXPECT_EQ(errors.take_gl_error(), 0u);
  EXPECT_EQ(recorder.calls, (std::vector<std::string>{"glNewList", "glBegin", "glAlphaFunc",
                                                      "glVertexPointer", "glEnd", "glEndList"}));
}

TEST_F(Guarded, CompileAndExecuteRefusesOnlyWhatIsNeverCompiled) {
  table.glNewList(1, kCOMPILE_AND_EXECUTE);
  table.glBegin(kPOINTS);
  table.glAlphaFunc(0x0204, 0.5f);  // compiled and run: the server raises the error
  EXPECT_EQ(errors.take_gl_error(), 0u);
  table.glVertexPointer(3, 0x1406, 0, nullptr);  // client state, inside a running primitive
  EXPECT_EQ(errors.take_gl_error(), kINVALID_OPERATION);
  table.glEndList();  // the server refuses it there and goes on compiling
  table.glEnd();
  table.glEndList();
  table.glVertexPointer(3, 0x1406, 0, nullptr);
  EXPECT_EQ(errors.take_gl_error(), 0u);
  EXPECT_EQ(recorder.calls,
            (std::vector<std::string>{"glNewList", "glBegin", "glAlphaFunc", "glEndList", "glEnd",
                                      "glEndList", "glVertexPointer"}));
}

TEST_F(Guarded, AListCalledInsideAPrimitiveMayEndIt) {
  table.glBegin(kPOINTS);
  table.glCallList(7);  // it may hold glEnd: what follows is the servers' to judge
  table.glAlphaFunc(0x0204, 0.5f);
  EXPECT_EQ(errors.take_gl_error(), 0u);
  EXPECT_EQ(recorder.calls, (std::vector<std::string>{"glBegin", "glCallList", "glAlphaFunc"}));
}

}  // namespace
}  // namespace tessera::pack
