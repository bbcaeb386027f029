#include "client_arrays.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "tessera/log.h"
#include "tessera/packer/generated.h"

namespace tessera::pack {
namespace {

constexpr GLenum kBYTE = 0x1400, kUBYTE = 0x1401, kSHORT = 0x1402, kUSHORT = 0x1403, kINT = 0x1404,
                 kUINT = 0x1405, kFLOAT = 0x1406, kDOUBLE = 0x140A, kHALF_FLOAT = 0x140B,
                 kFIXED = 0x140C, kINT_2_10_10_10_REV = 0x8D9F, kUINT_2_10_10_10_REV = 0x8368,
                 kUINT_10F_11F_11F_REV = 0x8C3B;
constexpr GLenum kVERTEX_ARRAY = 0x8074, kNORMAL_ARRAY = 0x8075, kCOLOR_ARRAY = 0x8076,
                 kINDEX_ARRAY = 0x8077, kTEXTURE_COORD_ARRAY = 0x8078, kEDGE_FLAG_ARRAY = 0x8079,
                 kFOG_COORD_ARRAY = 0x8457, kSECONDARY_COLOR_ARRAY = 0x845E;
constexpr GLenum kARRAY_BUFFER = 0x8892, kELEMENT_ARRAY_BUFFER = 0x8893, kTEXTURE0 = 0x84C0;

std::size_t type_size(GLenum t) {
  switch (t) {
    case kBYTE:
    case kUBYTE:
      return 1;
    case kSHORT:
    case kUSHORT:
      return 2;
    case kHALF_FLOAT:
      return 2;
    case kINT:
    case kUINT:
    case kFLOAT:
    case kFIXED:
      return 4;
    case kDOUBLE:
      return 8;
  }
  return 0;
}

// Bytes of one element of an array: its components, or one packed 32-bit word.
template <class A>
std::size_t element_bytes(const A& a) {
  if (a.type == kINT_2_10_10_10_REV || a.type == kUINT_2_10_10_10_REV ||
      a.type == kUINT_10F_11F_11F_REV)
    return 4;
  std::size_t comps = a.size == 0x80E1 ? 4 : std::size_t(std::max(a.size, 0));  // GL_BGRA
  return comps * type_size(a.type);
}

ClientArrays* self(void* s) {
  return static_cast<ClientArrays*>(s);
}

}  // namespace

void ClientArrays::forget_buffers(GLsizei n, const GLuint* names) {
  for (GLsizei i = 0; names && i < n; ++i) {
    if (names[i] == 0) continue;
    if (names[i] == st_.array_buffer) st_.array_buffer = 0;
    if (names[i] == st_.element_buffer) st_.element_buffer = 0;
  }
}

void ClientArrays::set(Array& a, GLint size, GLenum type, GLsizei stride, const void* p) {
  a.size = size;
  a.type = type;
  a.stride = stride;
  a.pointer = p;
  a.buffer = st_.array_buffer;
  if (!a.buffer) return;
  // In a buffer object the pointer is an offset: the server sets its array from it now.
  GLintptr offset = reinterpret_cast<GLintptr>(p);
  for (int k = 0; k < kAttribs; ++k) {
    if (&a == &st_.attrib[k]) return attrib_offset(GLuint(k), a, offset);
  }
  GLenum cap = &a == &st_.vertex      ? kVERTEX_ARRAY
               : &a == &st_.normal    ? kNORMAL_ARRAY
               : &a == &st_.color     ? kCOLOR_ARRAY
               : &a == &st_.secondary ? kSECONDARY_COLOR_ARRAY
               : &a == &st_.fog       ? kFOG_COORD_ARRAY
               : &a == &st_.index     ? kINDEX_ARRAY
               : &a == &st_.edge      ? kEDGE_FLAG_ARRAY
                                      : kTEXTURE_COORD_ARRAY;
  packer::pack_crArrayPointerOffset(*pk_, cap, size, type, stride, offset);
}

void ClientArrays::attrib_offset(GLuint index, const Array& a, GLintptr offset) {
  switch (a.kind) {
    case Array::Kind::kFloat:
      return packer::pack_crVertexAttribPointerOffset(*pk_, index, a.size, a.type, a.normalized,
                                                      a.stride, offset);
    case Array::Kind::kInteger:
      return packer::pack_crVertexAttribIPointerOffset(*pk_, index, a.size, a.type, a.stride,
                                                       offset);
    case Array::Kind::kDouble:
      return packer::pack_crVertexAttribLPointerOffset(*pk_, index, a.size, a.type, a.stride,
                                                       offset);
  }
}

ClientArrays::Array* ClientArrays::array_for(GLenum cap) {
  switch (cap) {
    case kVERTEX_ARRAY:
      return &st_.vertex;
    case kNORMAL_ARRAY:
      return &st_.normal;
    case kCOLOR_ARRAY:
      return &st_.color;
    case kINDEX_ARRAY:
      return &st_.index;
    case kTEXTURE_COORD_ARRAY:
      return &st_.tex[st_.client_active];
    case kEDGE_FLAG_ARRAY:
      return &st_.edge;
    case kFOG_COORD_ARRAY:
      return &st_.fog;
    case kSECONDARY_COLOR_ARRAY:
      return &st_.secondary;
  }
  return nullptr;
}

ClientArrays::Source ClientArrays::source() const {
  bool client = false, buffers = false;
  auto see = [&](const Array& a) {
    if (!a.enabled) return;
    (a.buffer ? buffers : client) = true;
  };
  for (const Array* a :
       {&st_.vertex, &st_.normal, &st_.color, &st_.secondary, &st_.fog, &st_.edge, &st_.index})
    see(*a);
  for (const Array& a : st_.tex) see(a);
  for (const Array& a : st_.attrib) see(a);
  if (client && buffers) return Source::kMixed;
  return client ? Source::kClient : buffers ? Source::kBuffers : Source::kNone;
}

void ClientArrays::upload_client_arrays(GLuint lo_vertex, GLuint hi_vertex, const Instancing* in) {
  // Names far above the ones the client hands out (counting up from 1).
  constexpr GLuint kScratchBase = 0xFFFF0000u;
  constexpr GLenum kSTREAM_DRAW = 0x88E0;
  GLuint next = kScratchBase;
  auto upload = [&](Array& a, std::size_t elem) -> bool {
    if (!a.enabled || a.buffer || !a.pointer) return false;
    if (!elem) return false;
    // An instanced attribute advances once per `divisor` instances, not per vertex (a draw
    // without instances reads its element 0).
    GLuint lo = lo_vertex, hi = hi_vertex;
    if (a.divisor) {
      lo = hi = in ? in->baseinstance : 0;
      if (in && in->instances > 1) hi += GLuint(in->instances - 1) / a.divisor;
    }
    std::size_t stride = a.stride ? static_cast<std::size_t>(a.stride) : elem;
    std::size_t start = std::size_t(lo) * stride, end = std::size_t(hi) * stride + elem;
    packer::pack_glBindBuffer(*pk_, kARRAY_BUFFER, next++);
    packer::pack_glBufferData(*pk_, kARRAY_BUFFER, GLsizeiptr(end), nullptr, kSTREAM_DRAW);
    packer::pack_glBufferSubData(*pk_, kARRAY_BUFFER, GLintptr(start), GLsizeiptr(end - start),
                                 static_cast<const unsigned char*>(a.pointer) + start);
    return true;
  };
  auto fixed = [&](Array& a, GLenum cap) {
    if (upload(a, element_bytes(a)))
      packer::pack_crArrayPointerOffset(*pk_, cap, a.size, a.type, a.stride, 0);
  };
  fixed(st_.vertex, kVERTEX_ARRAY);
  fixed(st_.normal, kNORMAL_ARRAY);
  fixed(st_.color, kCOLOR_ARRAY);
  fixed(st_.secondary, kSECONDARY_COLOR_ARRAY);
  fixed(st_.fog, kFOG_COORD_ARRAY);
  fixed(st_.index, kINDEX_ARRAY);
  fixed(st_.edge, kEDGE_FLAG_ARRAY);
  for (int u = 0; u < kTextureUnits; ++u) {
    Array& a = st_.tex[std::size_t(u)];
    if (!a.enabled || a.buffer) continue;
    packer::pack_glClientActiveTexture(*pk_, kTEXTURE0 + GLenum(u));
    fixed(a, kTEXTURE_COORD_ARRAY);
    packer::pack_glClientActiveTexture(*pk_, kTEXTURE0 + st_.client_active);
  }
  for (int k = 0; k < kAttribs; ++k) {
    Array& a = st_.attrib[std::size_t(k)];
    if (upload(a, element_bytes(a))) attrib_offset(GLuint(k), a, 0);
  }
  packer::pack_glBindBuffer(*pk_, kARRAY_BUFFER, st_.array_buffer);
  // Those arrays now point into the scratch buffers on the server; their next use as
  // client arrays uploads again, and a new pointer call sets them afresh.
}

bool ClientArrays::index_range(GLsizei count, GLenum type, const void* indices, GLuint* lo,
                               GLuint* hi) {
  std::size_t size = type_size(type);
  if ((size != 1 && size != 2 && size != 4) || count <= 0) return false;
  std::vector<unsigned char> fetched;
  const unsigned char* p = static_cast<const unsigned char*>(indices);
  if (st_.element_buffer) {
    // The indices are on the server: fetched to know which vertices the draw reads.
    fetched.resize(std::size_t(count) * size);
    out_->glGetBufferSubData(kELEMENT_ARRAY_BUFFER, reinterpret_cast<GLintptr>(indices),
                             GLsizeiptr(fetched.size()), fetched.data());
    p = fetched.data();
  }
  if (!p) return false;
  *lo = ~0u;
  *hi = 0;
  for (GLsizei k = 0; k < count; ++k) {
    GLuint idx = 0;
    if (size == 1) idx = p[k];
    if (size == 2) {
      GLushort v;
      std::memcpy(&v, p + std::size_t(k) * 2, 2);
      idx = v;
    }
    if (size == 4) std::memcpy(&idx, p + std::size_t(k) * 4, 4);
    *lo = std::min(*lo, idx);
    *hi = std::max(*hi, idx);
  }
  return true;
}

bool ClientArrays::refuse_mixed(const char* what) {
  if (!reported_) {
    reported_ = true;
    log_error(std::string(what) +
              ": a draw from both client arrays and buffer objects cannot be sent through the "
              "stream yet; the draw is dropped");
  }
  return true;
}

namespace {

// The element's address: stride 0 means tightly packed.
const unsigned char* at(const void* base, GLint i, GLsizei stride, std::size_t elem) {
  std::size_t step = stride ? static_cast<std::size_t>(stride) : elem;
  return static_cast<const unsigned char*>(base) + static_cast<std::size_t>(i) * step;
}

}  // namespace

void ClientArrays::element(GLint i) {
  const DispatchTable& t = *out_;
  // Attributes first, the vertex last: the vertex call is what emits the vertex.
  if (st_.normal.enabled) {
    const void* p = at(st_.normal.pointer, i, st_.normal.stride, 3 * type_size(st_.normal.type));
    switch (st_.normal.type) {
      case kBYTE:
        t.glNormal3bv(static_cast<const GLbyte*>(p));
        break;
      case kSHORT:
        t.glNormal3sv(static_cast<const GLshort*>(p));
        break;
      case kINT:
        t.glNormal3iv(static_cast<const GLint*>(p));
        break;
      case kFLOAT:
        t.glNormal3fv(static_cast<const GLfloat*>(p));
        break;
      case kDOUBLE:
        t.glNormal3dv(static_cast<const GLdouble*>(p));
        break;
    }
  }
  if (st_.color.enabled) {
    const void* p =
        at(st_.color.pointer, i, st_.color.stride, st_.color.size * type_size(st_.color.type));
    bool four = st_.color.size == 4;
    switch (st_.color.type) {
      case kBYTE:
        four ? t.glColor4bv(static_cast<const GLbyte*>(p))
             : t.glColor3bv(static_cast<const GLbyte*>(p));
        break;
      case kUBYTE:
        four ? t.glColor4ubv(static_cast<const GLubyte*>(p))
             : t.glColor3ubv(static_cast<const GLubyte*>(p));
        break;
      case kSHORT:
        four ? t.glColor4sv(static_cast<const GLshort*>(p))
             : t.glColor3sv(static_cast<const GLshort*>(p));
        break;
      case kUSHORT:
        four ? t.glColor4usv(static_cast<const GLushort*>(p))
             : t.glColor3usv(static_cast<const GLushort*>(p));
        break;
      case kINT:
        four ? t.glColor4iv(static_cast<const GLint*>(p))
             : t.glColor3iv(static_cast<const GLint*>(p));
        break;
      case kUINT:
        four ? t.glColor4uiv(static_cast<const GLuint*>(p))
             : t.glColor3uiv(static_cast<const GLuint*>(p));
        break;
      case kFLOAT:
        four ? t.glColor4fv(static_cast<const GLfloat*>(p))
             : t.glColor3fv(static_cast<const GLfloat*>(p));
        break;
      case kDOUBLE:
        four ? t.glColor4dv(static_cast<const GLdouble*>(p))
             : t.glColor3dv(static_cast<const GLdouble*>(p));
        break;
    }
  }
  if (st_.secondary.enabled) {
    const void* p =
        at(st_.secondary.pointer, i, st_.secondary.stride, 3 * type_size(st_.secondary.type));
    switch (st_.secondary.type) {
      case kBYTE:
        t.glSecondaryColor3bv(static_cast<const GLbyte*>(p));
        break;
      case kUBYTE:
        t.glSecondaryColor3ubv(static_cast<const GLubyte*>(p));
        break;
      case kSHORT:
        t.glSecondaryColor3sv(static_cast<const GLshort*>(p));
        break;
      case kUSHORT:
        t.glSecondaryColor3usv(static_cast<const GLushort*>(p));
        break;
      case kINT:
        t.glSecondaryColor3iv(static_cast<const GLint*>(p));
        break;
      case kUINT:
        t.glSecondaryColor3uiv(static_cast<const GLuint*>(p));
        break;
      case kFLOAT:
        t.glSecondaryColor3fv(static_cast<const GLfloat*>(p));
        break;
      case kDOUBLE:
        t.glSecondaryColor3dv(static_cast<const GLdouble*>(p));
        break;
    }
  }
  if (st_.fog.enabled) {
    const void* p = at(st_.fog.pointer, i, st_.fog.stride, type_size(st_.fog.type));
    if (st_.fog.type == kFLOAT) t.glFogCoordfv(static_cast<const GLfloat*>(p));
    if (st_.fog.type == kDOUBLE) t.glFogCoorddv(static_cast<const GLdouble*>(p));
  }
  if (st_.index.enabled) {
    const void* p = at(st_.index.pointer, i, st_.index.stride, type_size(st_.index.type));
    switch (st_.index.type) {
      case kUBYTE:
        t.glIndexubv(static_cast<const GLubyte*>(p));
        break;
      case kSHORT:
        t.glIndexsv(static_cast<const GLshort*>(p));
        break;
      case kINT:
        t.glIndexiv(static_cast<const GLint*>(p));
        break;
      case kFLOAT:
        t.glIndexfv(static_cast<const GLfloat*>(p));
        break;
      case kDOUBLE:
        t.glIndexdv(static_cast<const GLdouble*>(p));
        break;
    }
  }
  if (st_.edge.enabled) t.glEdgeFlagv(at(st_.edge.pointer, i, st_.edge.stride, 1));
  for (int u = 0; u < kTextureUnits; ++u) {
    const Array& a = st_.tex[u];
    if (!a.enabled) continue;
    const void* p = at(a.pointer, i, a.stride, a.size * type_size(a.type));
    GLenum unit = kTEXTURE0 + static_cast<GLenum>(u);
    // Whole vectors as floats or doubles; integer texture coordinates convert exactly.
    GLdouble v[4] = {0, 0, 0, 1};
    for (int k = 0; k < a.size && k < 4; ++k) {
      const unsigned char* e = static_cast<const unsigned char*>(p) + k * type_size(a.type);
      switch (a.type) {
        case kSHORT: {
          GLshort s;
          std::memcpy(&s, e, 2);
          v[k] = s;
          break;
        }
        case kINT: {
          GLint s;
          std::memcpy(&s, e, 4);
          v[k] = s;
          break;
        }
        case kFLOAT: {
          GLfloat s;
          std::memcpy(&s, e, 4);
          v[k] = s;
          break;
        }
        case kDOUBLE:
          std::memcpy(&v[k], e, 8);
          break;
      }
    }
    if (a.type == kFLOAT) {
      GLfloat f[4] = {static_cast<GLfloat>(v[0]), static_cast<GLfloat>(v[1]),
                      static_cast<GLfloat>(v[2]), static_cast<GLfloat>(v[3])};
      t.glMultiTexCoord4fv(unit, f);
    } else {
      t.glMultiTexCoord4dv(unit, v);
    }
  }
  // Generic attribute 0 is the vertex when its array is enabled (it takes precedence over
  // the vertex array): it goes last, as the call that emits the vertex.
  for (int k = kAttribs - 1; k >= 1; --k) {
    const Array& a = st_.attrib[k];
    if (a.enabled) attribute(GLuint(k), a, i);
  }
  if (st_.attrib[0].enabled) return attribute(0, st_.attrib[0], i);
  const Array* v = st_.vertex.enabled ? &st_.vertex : nullptr;
  if (!v) return;
  const void* p = at(v->pointer, i, v->stride, v->size * type_size(v->type));
  switch (v->type) {
    case kSHORT: {
      auto* s = static_cast<const GLshort*>(p);
      v->size == 2 ? t.glVertex2sv(s) : v->size == 3 ? t.glVertex3sv(s) : t.glVertex4sv(s);
      break;
    }
    case kINT: {
      auto* s = static_cast<const GLint*>(p);
      v->size == 2 ? t.glVertex2iv(s) : v->size == 3 ? t.glVertex3iv(s) : t.glVertex4iv(s);
      break;
    }
    case kFLOAT: {
      auto* s = static_cast<const GLfloat*>(p);
      v->size == 2 ? t.glVertex2fv(s) : v->size == 3 ? t.glVertex3fv(s) : t.glVertex4fv(s);
      break;
    }
    case kDOUBLE: {
      auto* s = static_cast<const GLdouble*>(p);
      v->size == 2 ? t.glVertex2dv(s) : v->size == 3 ? t.glVertex3dv(s) : t.glVertex4dv(s);
      break;
    }
  }
}

namespace {

// Missing components read as (0, 0, 0, 1): in the normalized calls 1 is the type's maximum.
template <class T>
void widen(const unsigned char* p, GLint size, T one, T out[4]) {
  out[0] = out[1] = out[2] = 0;
  out[3] = one;
  for (GLint k = 0; k < size && k < 4; ++k)
    std::memcpy(&out[k], p + std::size_t(k) * sizeof(T), sizeof(T));
}

float half_to_float(GLushort h) {
  int sign = (h >> 15) & 1, exp = (h >> 10) & 0x1F, mant = h & 0x3FF;
  float v;
  if (exp == 0)
    v = std::ldexp(float(mant), -24);
  else if (exp == 31)
    v = mant ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
  else
    v = std::ldexp(float(mant | 0x400), exp - 25);
  return sign ? -v : v;
}

}  // namespace

void ClientArrays::attribute(GLuint index, const Array& a, GLint i) const {
  const DispatchTable& t = *out_;
  const auto* p = at(a.pointer, i, a.stride, element_bytes(a));
  GLint size = a.size == 0x80E1 ? 4 : a.size;  // GL_BGRA
  if (a.type == kINT_2_10_10_10_REV || a.type == kUINT_2_10_10_10_REV ||
      a.type == kUINT_10F_11F_11F_REV) {
    GLuint packed;
    std::memcpy(&packed, p, 4);
    switch (size) {
      case 1:
        return t.glVertexAttribP1uiv(index, a.type, a.normalized, &packed);
      case 2:
        return t.glVertexAttribP2uiv(index, a.type, a.normalized, &packed);
      case 3:
        return t.glVertexAttribP3uiv(index, a.type, a.normalized, &packed);
      default:
        return t.glVertexAttribP4uiv(index, a.type, a.normalized, &packed);
    }
  }
  if (a.kind == Array::Kind::kDouble) {
    GLdouble d[4];
    widen<GLdouble>(p, size, 1.0, d);
    return t.glVertexAttribL4dv(index, d);
  }
  if (a.kind == Array::Kind::kInteger) {
    switch (a.type) {
      case kBYTE: {
        GLbyte v[4];
        widen<GLbyte>(p, size, 1, v);
        return t.glVertexAttribI4bv(index, v);
      }
      case kUBYTE: {
        GLubyte v[4];
        widen<GLubyte>(p, size, 1, v);
        return t.glVertexAttribI4ubv(index, v);
      }
      case kSHORT: {
        GLshort v[4];
        widen<GLshort>(p, size, 1, v);
        return t.glVertexAttribI4sv(index, v);
      }
      case kUSHORT: {
        GLushort v[4];
        widen<GLushort>(p, size, 1, v);
        return t.glVertexAttribI4usv(index, v);
      }
      case kINT: {
        GLint v[4];
        widen<GLint>(p, size, 1, v);
        return t.glVertexAttribI4iv(index, v);
      }
      case kUINT: {
        GLuint v[4];
        widen<GLuint>(p, size, 1, v);
        return t.glVertexAttribI4uiv(index, v);
      }
    }
    return;
  }
  // glVertexAttribPointer: integers convert to floats, normalized or not, by GL's own calls.
  const bool n = a.normalized;
  switch (a.type) {
    case kBYTE: {
      GLbyte v[4];
      widen<GLbyte>(p, size, n ? 127 : 1, v);
      return n ? t.glVertexAttrib4Nbv(index, v) : t.glVertexAttrib4bv(index, v);
    }
    case kUBYTE: {
      GLubyte v[4];
      widen<GLubyte>(p, size, n ? 255 : 1, v);
      if (a.size == 0x80E1) std::swap(v[0], v[2]);  // GL_BGRA: the bytes are B, G, R, A
      return n ? t.glVertexAttrib4Nubv(index, v) : t.glVertexAttrib4ubv(index, v);
    }
    case kSHORT: {
      GLshort v[4];
      widen<GLshort>(p, size, n ? 32767 : 1, v);
      return n ? t.glVertexAttrib4Nsv(index, v) : t.glVertexAttrib4sv(index, v);
    }
    case kUSHORT: {
      GLushort v[4];
      widen<GLushort>(p, size, n ? 65535 : 1, v);
      return n ? t.glVertexAttrib4Nusv(index, v) : t.glVertexAttrib4usv(index, v);
    }
    case kINT: {
      GLint v[4];
      widen<GLint>(p, size, n ? 2147483647 : 1, v);
      return n ? t.glVertexAttrib4Niv(index, v) : t.glVertexAttrib4iv(index, v);
    }
    case kUINT: {
      GLuint v[4];
      widen<GLuint>(p, size, n ? 4294967295u : 1u, v);
      return n ? t.glVertexAttrib4Nuiv(index, v) : t.glVertexAttrib4uiv(index, v);
    }
    case kFLOAT: {
      GLfloat v[4];
      widen<GLfloat>(p, size, 1.0f, v);
      return t.glVertexAttrib4fv(index, v);
    }
    case kDOUBLE: {
      GLdouble v[4];
      widen<GLdouble>(p, size, 1.0, v);
      return t.glVertexAttrib4dv(index, v);
    }
    case kHALF_FLOAT: {
      GLfloat v[4] = {0, 0, 0, 1};
      for (GLint k = 0; k < size && k < 4; ++k) {
        GLushort h;
        std::memcpy(&h, p + std::size_t(k) * 2, 2);
        v[k] = half_to_float(h);
      }
      return t.glVertexAttrib4fv(index, v);
    }
    case kFIXED: {
      GLfloat v[4] = {0, 0, 0, 1};
      for (GLint k = 0; k < size && k < 4; ++k) {
        GLint x;
        std::memcpy(&x, p + std::size_t(k) * 4, 4);
        v[k] = float(x) / 65536.0f;
      }
      return t.glVertexAttrib4fv(index, v);
    }
  }
}

bool ClientArrays::upload_instead() const {
  return upload_draws_ || (!st_.vertex.enabled && !st_.attrib[0].enabled);
}

void ClientArrays::draw(GLenum mode, GLint first, GLsizei count) {
  // Inside glBegin/glEnd a draw is GL's GL_INVALID_OPERATION and draws nothing: the server
  // says so; an expansion would add its vertices to the primitive being drawn.
  if (in_begin_) return next_.glDrawArrays(mode, first, count);
  Source src = source();
  if (src == Source::kNone || src == Source::kBuffers)
    return next_.glDrawArrays(mode, first, count);
  if (negative(count) || negative(first)) return;
  if (src == Source::kMixed || upload_instead()) {
    // The client arrays become buffer objects on the server for this draw.
    if (count <= 0 || first < 0) return next_.glDrawArrays(mode, first, count);
    upload_client_arrays(GLuint(first), GLuint(first + count - 1));
    return next_.glDrawArrays(mode, first, count);
  }
  if (count <= 0) return;
  out_->glBegin(mode);
  for (GLint i = first; i < first + count; ++i) element(i);
  out_->glEnd();
}

void ClientArrays::draw_indexed(GLenum mode, GLsizei count, GLenum type, const void* indices) {
  // The indices cannot travel as a pointer: a draw of none stands in, which GL refuses there
  // the same way (and compiles into a list as that error).
  if (in_begin_) return next_.glDrawArrays(mode, 0, count);
  Source src = source();
  if ((src == Source::kClient || src == Source::kMixed) && negative(count)) return;
  std::size_t size = type_size(type);
  if (src == Source::kMixed ||
      (src == Source::kClient && (st_.element_buffer || upload_instead()))) {
    // Client arrays become buffer objects on the server, over the range the indices use.
    GLuint lo = 0, hi = 0;
    if (!index_range(count, type, indices, &lo, &hi)) return;
    upload_client_arrays(lo, hi);
    src = Source::kBuffers;
  }
  if (src != Source::kClient) {
    // The vertices are on the server; the indices are an offset into its element buffer,
    // or travel with the draw.
    if (st_.element_buffer) {
      packer::pack_crDrawElementsOffset(*pk_, mode, count, type,
                                        reinterpret_cast<GLintptr>(indices));
    } else {
      GLsizei bytes = count > 0 ? static_cast<GLsizei>(count * size) : 0;
      packer::pack_crDrawElementsData(*pk_, mode, count, type, bytes, indices);
    }
    return;
  }
  if (!indices || (size != 1 && size != 2 && size != 4) || count <= 0) return;
  out_->glBegin(mode);
  for (GLsizei k = 0; k < count; ++k) {
    const unsigned char* e = static_cast<const unsigned char*>(indices) + k * size;
    GLuint idx = 0;
    if (size == 1) idx = *e;
    if (size == 2) {
      GLushort s;
      std::memcpy(&s, e, 2);
      idx = s;
    }
    if (size == 4) std::memcpy(&idx, e, 4);
    element(static_cast<GLint>(idx));
  }
  out_->glEnd();
}

// GL's client attribute stack is at least 16 deep, Mesa's exactly: a push beyond it is GL's
// error and saves nothing, and so here.
constexpr std::size_t kClientAttribDepth = 16;
constexpr GLbitfield kClientVertexArrayBit = 0x2;

void ClientArrays::push(GLbitfield mask) {
  if (stack_.size() >= kClientAttribDepth) return;
  stack_.push_back({(mask & kClientVertexArrayBit) != 0, st_});
}

void ClientArrays::pop() {
  if (stack_.empty()) return;
  if (stack_.back().arrays) st_ = stack_.back().state;
  stack_.pop_back();
}

// glInterleavedArrays as GL 2.1 (section 2.8, table 2.5) defines it: enables, disables and
// pointer calls through this table, so the server's arrays and these follow alike.
void ClientArrays::interleaved(GLenum format, GLsizei stride, const void* pointer) {
  struct Layout {
    GLenum format;
    bool et, ec, en;
    GLint st, sc, sv;
    GLenum tc;
    int pc, pn, pv, s;  // offsets and size in bytes
  };
  constexpr int f = 4, c = 4;
  static const Layout kLayouts[] = {
      {0x2A20, false, false, false, 0, 0, 2, 0, 0, 0, 0, 2 * f},                     // V2F
      {0x2A21, false, false, false, 0, 0, 3, 0, 0, 0, 0, 3 * f},                     // V3F
      {0x2A22, false, true, false, 0, 4, 2, kUBYTE, 0, 0, c, c + 2 * f},             // C4UB_V2F
      {0x2A23, false, true, false, 0, 4, 3, kUBYTE, 0, 0, c, c + 3 * f},             // C4UB_V3F
      {0x2A24, false, true, false, 0, 3, 3, kFLOAT, 0, 0, 3 * f, 6 * f},             // C3F_V3F
      {0x2A25, false, false, true, 0, 0, 3, 0, 0, 0, 3 * f, 6 * f},                  // N3F_V3F
      {0x2A26, false, true, true, 0, 4, 3, kFLOAT, 0, 4 * f, 7 * f, 10 * f},         // C4F_N3F_V3F
      {0x2A27, true, false, false, 2, 0, 3, 0, 0, 0, 2 * f, 5 * f},                  // T2F_V3F
      {0x2A28, true, false, false, 4, 0, 4, 0, 0, 0, 4 * f, 8 * f},                  // T4F_V4F
      {0x2A29, true, true, false, 2, 4, 3, kUBYTE, 2 * f, 0, c + 2 * f, c + 5 * f},  // T2F_C4UB_V3F
      {0x2A2A, true, true, false, 2, 3, 3, kFLOAT, 2 * f, 0, 5 * f, 8 * f},          // T2F_C3F_V3F
      {0x2A2B, true, false, true, 2, 0, 3, 0, 0, 2 * f, 5 * f, 8 * f},               // T2F_N3F_V3F
      {0x2A2C, true, true, true, 2, 4, 3, kFLOAT, 2 * f, 6 * f, 9 * f, 12 * f},   // T2F_C4F_N3F_V3F
      {0x2A2D, true, true, true, 4, 4, 4, kFLOAT, 4 * f, 8 * f, 11 * f, 15 * f},  // T4F_C4F_N3F_V4F
  };
  const Layout* l = nullptr;
  for (const Layout& k : kLayouts)
    if (k.format == format) l = &k;
  if (!l || stride < 0) {
    // GL's own error (an unknown format, a negative stride): the server raises it.
    return next_.glInterleavedArrays(format, stride, nullptr);
  }
  const DispatchTable& t = *out_;
  const auto* p = static_cast<const unsigned char*>(pointer);
  GLsizei str = stride ? stride : l->s;
  for (GLenum cap : {kEDGE_FLAG_ARRAY, kINDEX_ARRAY, kSECONDARY_COLOR_ARRAY, kFOG_COORD_ARRAY})
    t.glDisableClientState(cap);
  if (l->et) {
    t.glEnableClientState(kTEXTURE_COORD_ARRAY);
    t.glTexCoordPointer(l->st, kFLOAT, str, p);
  } else {
    t.glDisableClientState(kTEXTURE_COORD_ARRAY);
  }
  if (l->ec) {
    t.glEnableClientState(kCOLOR_ARRAY);
    t.glColorPointer(l->sc, l->tc, str, p + l->pc);
  } else {
    t.glDisableClientState(kCOLOR_ARRAY);
  }
  if (l->en) {
    t.glEnableClientState(kNORMAL_ARRAY);
    t.glNormalPointer(kFLOAT, str, p + l->pn);
  } else {
    t.glDisableClientState(kNORMAL_ARRAY);
  }
  t.glEnableClientState(kVERTEX_ARRAY);
  t.glVertexPointer(l->sv, kFLOAT, str, p + l->pv);
}

void ClientArrays::bind_vertex_array(GLuint vao) {
  if (vao == st_.vertex_array) return;
  State next;
  if (auto it = vertex_arrays_.find(vao); it != vertex_arrays_.end()) next = it->second;
  vertex_arrays_[st_.vertex_array] = st_;
  next.array_buffer = st_.array_buffer;
  next.client_active = st_.client_active;
  next.vertex_array = vao;
  st_ = next;
}

void ClientArrays::delete_vertex_arrays(GLsizei n, const GLuint* names) {
  for (GLsizei i = 0; names && i < n; ++i) {
    if (names[i] == 0) continue;
    // Deleting the bound object binds the default one (GL 4.6, 10.3.1).
    if (names[i] == st_.vertex_array) bind_vertex_array(0);
    vertex_arrays_.erase(names[i]);
  }
}

void ClientArrays::defaults(GLbitfield mask) {
  if (mask & kClientVertexArrayBit) st_ = State{};
}

void ClientArrays::install(DispatchTable& t, const DispatchTable* out, packer::Packer* pk) {
  out_ = out;
  pk_ = pk;
  next_ = t;
  t.glVertexPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                         self(s)->set(self(s)->st_.vertex, size, type, stride, p);
                       },
                       this};
  t.glNormalPointer = {[](void* s, GLenum type, GLsizei stride, const void* p) {
                         self(s)->set(self(s)->st_.normal, 3, type, stride, p);
                       },
                       this};
  t.glColorPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                        self(s)->set(self(s)->st_.color, size, type, stride, p);
                      },
                      this};
  t.glSecondaryColorPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                                 self(s)->set(self(s)->st_.secondary, size, type, stride, p);
                               },
                               this};
  t.glFogCoordPointer = {[](void* s, GLenum type, GLsizei stride, const void* p) {
                           self(s)->set(self(s)->st_.fog, 1, type, stride, p);
                         },
                         this};
  t.glEdgeFlagPointer = {[](void* s, GLsizei stride, const void* p) {
                           self(s)->set(self(s)->st_.edge, 1, kUBYTE, stride, p);
                         },
                         this};
  t.glTexCoordPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                           auto* c = self(s);
                           c->set(c->st_.tex[c->st_.client_active], size, type, stride, p);
                         },
                         this};
  t.glVertexAttribPointer = {[](void* s, GLuint index, GLint size, GLenum type,
                                GLboolean normalized, GLsizei stride, const void* p) {
                               auto* c = self(s);
                               if (index >= kAttribs) return;
                               c->st_.attrib[index].kind = Array::Kind::kFloat;
                               c->st_.attrib[index].normalized = normalized;
                               c->set(c->st_.attrib[index], size, type, stride, p);
                             },
                             this};
  t.glIndexPointer = {[](void* s, GLenum type, GLsizei stride, const void* p) {
                        self(s)->set(self(s)->st_.index, 1, type, stride, p);
                      },
                      this};
  auto integer_pointer = [](void* s, GLuint index, GLint size, GLenum type, GLsizei stride,
                            const void* p) {
    auto* c = self(s);
    if (index >= kAttribs) return;
    c->st_.attrib[index].kind = Array::Kind::kInteger;
    c->st_.attrib[index].normalized = false;
    c->set(c->st_.attrib[index], size, type, stride, p);
  };
  t.glVertexAttribIPointer = {integer_pointer, this};
  t.glVertexAttribIPointerEXT = {integer_pointer, this};
  auto double_pointer = [](void* s, GLuint index, GLint size, GLenum type, GLsizei stride,
                           const void* p) {
    auto* c = self(s);
    if (index >= kAttribs) return;
    c->st_.attrib[index].kind = Array::Kind::kDouble;
    c->st_.attrib[index].normalized = false;
    c->set(c->st_.attrib[index], size, type, stride, p);
  };
  t.glVertexAttribLPointer = {double_pointer, this};
  t.glVertexAttribLPointerEXT = {double_pointer, this};
  auto bind_vao = [](void* s, GLuint vao) {
    self(s)->bind_vertex_array(vao);
    self(s)->next_.glBindVertexArray(vao);
  };
  t.glBindVertexArray = {bind_vao, this};
  t.glBindVertexArrayOES = {bind_vao, this};
  auto delete_vaos = [](void* s, GLsizei n, const GLuint* names) {
    self(s)->delete_vertex_arrays(n, names);
    self(s)->next_.glDeleteVertexArrays(n, names);
  };
  t.glDeleteVertexArrays = {delete_vaos, this};
  t.glDeleteVertexArraysOES = {delete_vaos, this};
  t.glEnableVertexAttribArray = {[](void* s, GLuint index) {
                                   if (index < kAttribs) self(s)->st_.attrib[index].enabled = true;
                                   self(s)->next_.glEnableVertexAttribArray(index);
                                 },
                                 this};
  t.glDisableVertexAttribArray = {[](void* s, GLuint index) {
                                    if (index < kAttribs)
                                      self(s)->st_.attrib[index].enabled = false;
                                    self(s)->next_.glDisableVertexAttribArray(index);
                                  },
                                  this};
  t.glClientActiveTexture = {[](void* s, GLenum unit) {
                               GLuint u = unit - kTEXTURE0;
                               if (u < kTextureUnits) self(s)->st_.client_active = u;
                               self(s)->next_.glClientActiveTexture(unit);
                             },
                             this};
  t.glPushClientAttrib = {[](void* s, GLbitfield mask) {
                            self(s)->push(mask);
                            self(s)->next_.glPushClientAttrib(mask);
                          },
                          this};
  t.glPopClientAttrib = {[](void* s) {
                           self(s)->pop();
                           self(s)->next_.glPopClientAttrib();
                         },
                         this};
  t.glPushClientAttribDefaultEXT = {[](void* s, GLbitfield mask) {
                                      self(s)->push(mask);
                                      self(s)->defaults(mask);
                                      self(s)->next_.glPushClientAttribDefaultEXT(mask);
                                    },
                                    this};
  t.glClientAttribDefaultEXT = {[](void* s, GLbitfield mask) {
                                  self(s)->defaults(mask);
                                  self(s)->next_.glClientAttribDefaultEXT(mask);
                                },
                                this};
  // Enables go to the server too: draws from buffer objects need them there, and the
  // expansion of client-array draws (Begin/End) does not look at them.
  t.glEnableClientState = {[](void* s, GLenum cap) {
                             if (Array* a = self(s)->array_for(cap)) a->enabled = true;
                             self(s)->next_.glEnableClientState(cap);
                           },
                           this};
  t.glDisableClientState = {[](void* s, GLenum cap) {
                              if (Array* a = self(s)->array_for(cap)) a->enabled = false;
                              self(s)->next_.glDisableClientState(cap);
                            },
                            this};
  t.glBegin = {[](void* s, GLenum mode) {
                 self(s)->in_begin_ = true;
                 self(s)->next_.glBegin(mode);
               },
               this};
  t.glEnd = {[](void* s) {
               self(s)->in_begin_ = false;
               self(s)->next_.glEnd();
             },
             this};
  // Mesa's compatibility profile takes the array caps in glEnable/glDisable too.
  t.glEnable = {[](void* s, GLenum cap) {
                  if (Array* a = self(s)->array_for(cap)) a->enabled = true;
                  self(s)->next_.glEnable(cap);
                },
                this};
  t.glDisable = {[](void* s, GLenum cap) {
                   if (Array* a = self(s)->array_for(cap)) a->enabled = false;
                   self(s)->next_.glDisable(cap);
                 },
                 this};
  t.glBindBuffer = {[](void* s, GLenum target, GLuint buffer) {
                      if (target == kARRAY_BUFFER) self(s)->st_.array_buffer = buffer;
                      if (target == kELEMENT_ARRAY_BUFFER) self(s)->st_.element_buffer = buffer;
                      self(s)->next_.glBindBuffer(target, buffer);
                    },
                    this};
  t.glBindBufferARB = {[](void* s, GLenum target, GLuint buffer) {
                         if (target == kARRAY_BUFFER) self(s)->st_.array_buffer = buffer;
                         if (target == kELEMENT_ARRAY_BUFFER) self(s)->st_.element_buffer = buffer;
                         self(s)->next_.glBindBufferARB(target, buffer);
                       },
                       this};
  // Deleting a bound buffer unbinds it (GL 1.5, 2.9): later pointers are client memory again.
  t.glDeleteBuffers = {[](void* s, GLsizei n, const GLuint* names) {
                         self(s)->forget_buffers(n, names);
                         self(s)->next_.glDeleteBuffers(n, names);
                       },
                       this};
  t.glDeleteBuffersARB = {[](void* s, GLsizei n, const GLuint* names) {
                            self(s)->forget_buffers(n, names);
                            self(s)->next_.glDeleteBuffersARB(n, names);
                          },
                          this};
  t.glArrayElement = {[](void* s, GLint i) {
                        auto* c = self(s);
                        Source src = c->source();
                        if (src == Source::kClient) return c->element(i);
                        if (src == Source::kMixed && i >= 0)
                          c->upload_client_arrays(GLuint(i), GLuint(i));
                        c->next_.glArrayElement(i);
                      },
                      this};
  t.glDrawArrays = {
      [](void* s, GLenum mode, GLint first, GLsizei count) { self(s)->draw(mode, first, count); },
      this};
  t.glDrawElements = {[](void* s, GLenum mode, GLsizei count, GLenum type, const void* idx) {
                        self(s)->draw_indexed(mode, count, type, idx);
                      },
                      this};
  // One draw per range, each as its own glDrawArrays/glDrawElements (GL defines them so).
  t.glMultiDrawArrays = {
      [](void* s, GLenum mode, const GLint* first, const GLsizei* count, GLsizei n) {
        if (self(s)->negative(n)) return;
        // A negative count anywhere makes the whole call GL's error: nothing is drawn.
        for (GLsizei i = 0; count && i < n; ++i)
          if (self(s)->negative(count[i])) return;
        for (GLsizei i = 0; first && count && i < n; ++i)
          self(s)->out_->glDrawArrays(mode, first[i], count[i]);
      },
      this};
  t.glMultiDrawElements = {[](void* s, GLenum mode, const GLsizei* count, GLenum type,
                              const void* const* idx, GLsizei n) {
                             if (self(s)->negative(n)) return;
                             for (GLsizei i = 0; count && i < n; ++i)
                               if (self(s)->negative(count[i])) return;
                             for (GLsizei i = 0; count && idx && i < n; ++i)
                               self(s)->out_->glDrawElements(mode, count[i], type, idx[i]);
                           },
                           this};
  // IBM's form: a mode per draw, `stride` bytes apart.
  t.glMultiModeDrawArraysIBM = {[](void* s, const GLenum* mode, const GLint* first,
                                   const GLsizei* count, GLsizei n, GLint stride) {
                                  auto* m = reinterpret_cast<const unsigned char*>(mode);
                                  for (GLsizei i = 0; mode && first && count && i < n; ++i) {
                                    GLenum mi;
                                    std::memcpy(&mi, m + std::size_t(i) * std::size_t(stride), 4);
                                    self(s)->out_->glDrawArrays(mi, first[i], count[i]);
                                  }
                                },
                                this};
  t.glMultiModeDrawElementsIBM = {[](void* s, const GLenum* mode, const GLsizei* count, GLenum type,
                                     const void* const* idx, GLsizei n, GLint stride) {
                                    auto* m = reinterpret_cast<const unsigned char*>(mode);
                                    for (GLsizei i = 0; mode && count && idx && i < n; ++i) {
                                      GLenum mi;
                                      std::memcpy(&mi, m + std::size_t(i) * std::size_t(stride), 4);
                                      self(s)->out_->glDrawElements(mi, count[i], type, idx[i]);
                                    }
                                  },
                                  this};
  // EXT_vertex_array: the same arrays, with an element count the GL ignores.
  t.glVertexPointerEXT = {
      [](void* s, GLint size, GLenum type, GLsizei stride, GLsizei, const void* p) {
        self(s)->set(self(s)->st_.vertex, size, type, stride, p);
      },
      this};
  t.glNormalPointerEXT = {[](void* s, GLenum type, GLsizei stride, GLsizei, const void* p) {
                            self(s)->set(self(s)->st_.normal, 3, type, stride, p);
                          },
                          this};
  t.glColorPointerEXT = {
      [](void* s, GLint size, GLenum type, GLsizei stride, GLsizei, const void* p) {
        self(s)->set(self(s)->st_.color, size, type, stride, p);
      },
      this};
  t.glIndexPointerEXT = {[](void* s, GLenum type, GLsizei stride, GLsizei, const void* p) {
                           self(s)->set(self(s)->st_.index, 1, type, stride, p);
                         },
                         this};
  t.glTexCoordPointerEXT = {
      [](void* s, GLint size, GLenum type, GLsizei stride, GLsizei, const void* p) {
        auto* c = self(s);
        c->set(c->st_.tex[c->st_.client_active], size, type, stride, p);
      },
      this};
  t.glEdgeFlagPointerEXT = {[](void* s, GLsizei stride, GLsizei, const GLboolean* p) {
                              self(s)->set(self(s)->st_.edge, 1, kUBYTE, stride, p);
                            },
                            this};
  // The pointers are the program's own: answered here (GL 2.1, 6.1.11).
  t.glGetPointerv = {[](void* s, GLenum pname, void** out) {
                       auto* c = self(s);
                       if (!out) return;
                       if (const Array* a = c->array_for(pname - (0x808E - kVERTEX_ARRAY));
                           a && pname >= 0x808E && pname <= 0x8093) {
                         *out = const_cast<void*>(a->pointer);
                         return;
                       }
                       if (pname == 0x8456)
                         return void(*out = const_cast<void*>(c->st_.fog.pointer));
                       if (pname == 0x845D)
                         return void(*out = const_cast<void*>(c->st_.secondary.pointer));
                       c->next_.glGetPointerv(pname, out);
                     },
                     this};
  t.glGetPointervEXT = t.glGetPointerv;
  t.glGetVertexAttribPointerv = {
      [](void* s, GLuint index, GLenum pname, void** out) {
        auto* c = self(s);
        if (out && index < kAttribs && pname == 0x8645)
          return void(*out = const_cast<void*>(c->st_.attrib[index].pointer));
        c->next_.glGetVertexAttribPointerv(index, pname, out);
      },
      this};
  t.glGetVertexAttribPointervARB = t.glGetVertexAttribPointerv;
  t.glDrawArraysEXT = t.glDrawArrays;
  t.glArrayElementEXT = t.glArrayElement;
  t.glInterleavedArrays = {[](void* s, GLenum format, GLsizei stride, const void* p) {
                             self(s)->interleaved(format, stride, p);
                           },
                           this};
  t.glMultiDrawArraysEXT = t.glMultiDrawArrays;
  t.glMultiDrawElementsEXT = t.glMultiDrawElements;
  t.glDrawRangeElements = {[](void* s, GLenum mode, GLuint, GLuint, GLsizei count, GLenum type,
                              const void* idx) { self(s)->draw_indexed(mode, count, type, idx); },
                           this};
  install_instanced(t);
  install_queries(t);
}

}  // namespace tessera::pack
