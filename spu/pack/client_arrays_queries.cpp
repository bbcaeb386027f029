// ClientArrays: the array state glGet* and glGetVertexAttrib* name (GL 2.1, table 6.6-6.8).
// A client array's pointer call never reaches the server, so the server would answer its
// defaults; the values the program set are here, for client arrays and buffer arrays alike
// (the pointer calls of both pass through ClientArrays), per vertex array object.

#include <type_traits>

#include "client_arrays.h"

namespace tessera::pack {
namespace {

ClientArrays* self(void* s) {
  return static_cast<ClientArrays*>(s);
}

}  // namespace

bool ClientArrays::array_value(GLenum pname, GLint* out) const {
  auto sst = [&](const Array& a, int what) {
    *out = what == 0 ? a.size : what == 1 ? GLint(a.type) : a.stride;
    return true;
  };
  switch (pname) {
    case 0x807A:
      return sst(st_.vertex, 0);  // GL_VERTEX_ARRAY_SIZE
    case 0x807B:
      return sst(st_.vertex, 1);
    case 0x807C:
      return sst(st_.vertex, 2);
    case 0x807E:
      return sst(st_.normal, 1);  // GL_NORMAL_ARRAY_TYPE
    case 0x807F:
      return sst(st_.normal, 2);
    case 0x8081:
      return sst(st_.color, 0);  // GL_COLOR_ARRAY_SIZE
    case 0x8082:
      return sst(st_.color, 1);
    case 0x8083:
      return sst(st_.color, 2);
    case 0x8085:
      return sst(st_.index, 1);  // GL_INDEX_ARRAY_TYPE
    case 0x8086:
      return sst(st_.index, 2);
    case 0x8088:
      return sst(st_.tex[st_.client_active], 0);  // GL_TEXTURE_COORD_ARRAY_SIZE
    case 0x8089:
      return sst(st_.tex[st_.client_active], 1);
    case 0x808A:
      return sst(st_.tex[st_.client_active], 2);
    case 0x808C:
      return sst(st_.edge, 2);  // GL_EDGE_FLAG_ARRAY_STRIDE
    case 0x8454:
      return sst(st_.fog, 1);  // GL_FOG_COORD_ARRAY_TYPE
    case 0x8455:
      return sst(st_.fog, 2);
    case 0x845A:
      return sst(st_.secondary, 0);  // GL_SECONDARY_COLOR_ARRAY_SIZE
    case 0x845B:
      return sst(st_.secondary, 1);
    case 0x845C:
      return sst(st_.secondary, 2);
  }
  return false;
}

bool ClientArrays::attrib_value(GLuint index, GLenum pname, GLint* out) const {
  if (index >= kAttribs) return false;  // GL's GL_INVALID_VALUE, from the server
  const Array& a = st_.attrib[index];
  switch (pname) {
    case 0x8623:
      *out = a.size;
      return true;  // GL_VERTEX_ATTRIB_ARRAY_SIZE
    case 0x8624:
      *out = a.stride;
      return true;
    case 0x8625:
      *out = GLint(a.type);
      return true;
    case 0x886A:
      *out = a.normalized ? 1 : 0;
      return true;  // _NORMALIZED
    case 0x88FD:
      *out = a.kind == Array::Kind::kInteger ? 1 : 0;
      return true;  // _INTEGER
    case 0x88FE:
      *out = GLint(a.divisor);
      return true;  // _DIVISOR
  }
  return false;
}

void ClientArrays::install_queries(DispatchTable& t) {
  // Booleans as GL converts integers (nonzero is GL_TRUE), floats and doubles exactly.
  t.glGetIntegerv = {[](void* s, GLenum pname, GLint* out) {
                       if (out && self(s)->array_value(pname, out)) return;
                       self(s)->next_.glGetIntegerv(pname, out);
                     },
                     this};
  t.glGetFloatv = {[](void* s, GLenum pname, GLfloat* out) {
                     GLint v;
                     if (out && self(s)->array_value(pname, &v)) return void(*out = GLfloat(v));
                     self(s)->next_.glGetFloatv(pname, out);
                   },
                   this};
  t.glGetDoublev = {[](void* s, GLenum pname, GLdouble* out) {
                      GLint v;
                      if (out && self(s)->array_value(pname, &v)) return void(*out = GLdouble(v));
                      self(s)->next_.glGetDoublev(pname, out);
                    },
                    this};
  t.glGetBooleanv = {[](void* s, GLenum pname, GLboolean* out) {
                       GLint v;
                       if (out && self(s)->array_value(pname, &v)) return void(*out = v != 0);
                       self(s)->next_.glGetBooleanv(pname, out);
                     },
                     this};
  t.glGetVertexAttribiv = {[](void* s, GLuint index, GLenum pname, GLint* out) {
                             if (out && self(s)->attrib_value(index, pname, out)) return;
                             self(s)->next_.glGetVertexAttribiv(index, pname, out);
                           },
                           this};
  t.glGetVertexAttribfv = {[](void* s, GLuint index, GLenum pname, GLfloat* out) {
                             GLint v;
                             if (out && self(s)->attrib_value(index, pname, &v))
                               return void(*out = GLfloat(v));
                             self(s)->next_.glGetVertexAttribfv(index, pname, out);
                           },
                           this};
  t.glGetVertexAttribdv = {[](void* s, GLuint index, GLenum pname, GLdouble* out) {
                             GLint v;
                             if (out && self(s)->attrib_value(index, pname, &v))
                               return void(*out = GLdouble(v));
                             self(s)->next_.glGetVertexAttribdv(index, pname, out);
                           },
                           this};
  t.glGetVertexAttribIiv = {[](void* s, GLuint index, GLenum pname, GLint* out) {
                              if (out && self(s)->attrib_value(index, pname, out)) return;
                              self(s)->next_.glGetVertexAttribIiv(index, pname, out);
                            },
                            this};
}

}  // namespace tessera::pack
