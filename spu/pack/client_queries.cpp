#include "client_queries.h"

#include <string>

namespace tessera::pack {
namespace {

const DispatchTable* self(void* s) {
  return static_cast<const DispatchTable*>(s);
}

std::string join(GLsizei count, const GLchar* const* names) {
  std::string joined;
  for (GLsizei i = 0; names && i < count; ++i) {
    if (names[i]) joined.append(names[i]);
    joined.push_back('\0');
  }
  return joined;
}

constexpr GLenum kUNIFORM_BLOCK_ACTIVE_UNIFORMS = 0x8A42,
                 kUNIFORM_BLOCK_ACTIVE_UNIFORM_INDICES = 0x8A43;
constexpr GLenum kCOEFF = 0x0A00, kORDER = 0x0A01, kDOMAIN = 0x0A02;
constexpr GLenum kINT = 0x1404, kFLOAT = 0x1406, kDOUBLE = 0x140A;

// GL_MAP1_* 1, GL_MAP2_* 2, anything else 0 (GL raises its error on the server).
int map_dimensions(GLenum target) {
  if (target >= 0x0D90 && target <= 0x0D98) return 1;
  if (target >= 0x0DB0 && target <= 0x0DB8) return 2;
  return 0;
}

int map_components(GLenum target) {
  constexpr int kPerTarget[9] = {4, 1, 3, 1, 2, 3, 4, 3, 4};
  if (target >= 0x0D90 && target <= 0x0D98) return kPerTarget[target - 0x0D90];
  if (target >= 0x0DB0 && target <= 0x0DB8) return kPerTarget[target - 0x0DB0];
  return 0;
}

// The values glGetMap*v writes for `query`: 0 where GL refuses (it raises the error).
GLsizei map_value_count(const DispatchTable* out, GLenum target, GLenum query) {
  int dims = map_dimensions(target);
  if (!dims) return 0;
  if (query == kORDER) return dims;
  if (query == kDOMAIN) return 2 * dims;
  if (query != kCOEFF) return 0;
  GLint order[2] = {0, 1};
  out->crGetMapValues(target, kORDER, kINT, dims, reinterpret_cast<GLuint*>(order));
  if (order[0] < 1 || order[1] < 1) return 0;
  return order[0] * (dims == 2 ? order[1] : 1) * map_components(target);
}

template <GLenum kType, class T>
void get_map(void* s, GLenum target, GLenum query, T* v) {
  const DispatchTable* out = self(s);
  GLsizei n = map_value_count(out, target, query);
  out->crGetMapValues(target, query, kType, v ? n : 0, reinterpret_cast<GLuint*>(v));
}

}  // namespace

void install_client_queries(DispatchTable& t, const DispatchTable* out) {
  void* s = const_cast<DispatchTable*>(out);
  t.glGetActiveUniformBlockiv = {
      [](void* s, GLuint program, GLuint index, GLenum pname, GLint* params) {
        GLsizei count = 1;
        if (pname == kUNIFORM_BLOCK_ACTIVE_UNIFORM_INDICES) {
          GLint n = 0;
          self(s)->crGetActiveUniformBlockiv(program, index, kUNIFORM_BLOCK_ACTIVE_UNIFORMS, 1, &n);
          if (n <= 0) return;  // no uniforms, or GL's error already raised
          count = n;
        }
        self(s)->crGetActiveUniformBlockiv(program, index, pname, params ? count : 0, params);
      },
      s};
  t.glGetUniformIndices = {
      [](void* s, GLuint program, GLsizei count, const GLchar* const* names, GLuint* indices) {
        std::string joined = join(count, names);
        self(s)->crGetUniformIndices(program, count, GLsizei(joined.size()), joined.data(),
                                     indices);
      },
      s};
  t.glTransformFeedbackVaryings = {
      [](void* s, GLuint program, GLsizei count, const GLchar* const* names, GLenum mode) {
        std::string joined = join(count, names);
        self(s)->crTransformFeedbackVaryings(program, count, GLsizei(joined.size()), joined.data(),
                                             mode);
      },
      s};
  t.glGetMapdv = {&get_map<kDOUBLE, GLdouble>, s};
  t.glGetMapfv = {&get_map<kFLOAT, GLfloat>, s};
  t.glGetMapiv = {&get_map<kINT, GLint>, s};
}

}  // namespace tessera::pack
