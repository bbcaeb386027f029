#include "client_arrays.h"

#include <cstring>
#include <string>

#include "tessera/log.h"
#include "tessera/packer/generated.h"

namespace tessera::pack {
namespace {

constexpr GLenum kBYTE = 0x1400, kUBYTE = 0x1401, kSHORT = 0x1402, kUSHORT = 0x1403, kINT = 0x1404,
                 kUINT = 0x1405, kFLOAT = 0x1406, kDOUBLE = 0x140A;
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
    case kINT:
    case kUINT:
    case kFLOAT:
      return 4;
    case kDOUBLE:
      return 8;
  }
  return 0;
}

ClientArrays* self(void* s) {
  return static_cast<ClientArrays*>(s);
}

}  // namespace

void ClientArrays::forget_buffers(GLsizei n, const GLuint* names) {
  for (GLsizei i = 0; names && i < n; ++i) {
    if (names[i] == 0) continue;
    if (names[i] == array_buffer_) array_buffer_ = 0;
    if (names[i] == element_buffer_) element_buffer_ = 0;
  }
}

void ClientArrays::set(Array& a, GLint size, GLenum type, GLsizei stride, const void* p) {
  a.size = size;
  a.type = type;
  a.stride = stride;
  a.pointer = p;
  a.buffer = array_buffer_;
  if (!a.buffer) return;
  // In a buffer object the pointer is an offset: the server sets its array from it now.
  GLintptr offset = reinterpret_cast<GLintptr>(p);
  for (int k = 0; k < kAttribs; ++k) {
    if (&a == &attrib_[k]) {
      packer::pack_crVertexAttribPointerOffset(*pk_, k, size, type, a.normalized, stride, offset);
      return;
    }
  }
  GLenum cap = &a == &vertex_      ? kVERTEX_ARRAY
               : &a == &normal_    ? kNORMAL_ARRAY
               : &a == &color_     ? kCOLOR_ARRAY
               : &a == &secondary_ ? kSECONDARY_COLOR_ARRAY
               : &a == &fog_       ? kFOG_COORD_ARRAY
                                   : kTEXTURE_COORD_ARRAY;
  packer::pack_crArrayPointerOffset(*pk_, cap, size, type, stride, offset);
}

ClientArrays::Array* ClientArrays::array_for(GLenum cap) {
  switch (cap) {
    case kVERTEX_ARRAY:
      return &vertex_;
    case kNORMAL_ARRAY:
      return &normal_;
    case kCOLOR_ARRAY:
      return &color_;
    case kINDEX_ARRAY:
      return &index_;
    case kTEXTURE_COORD_ARRAY:
      return &tex_[client_active_];
    case kEDGE_FLAG_ARRAY:
      return &edge_;
    case kFOG_COORD_ARRAY:
      return &fog_;
    case kSECONDARY_COLOR_ARRAY:
      return &secondary_;
  }
  return nullptr;
}

ClientArrays::Source ClientArrays::source() const {
  bool client = false, buffers = false;
  auto see = [&](const Array& a) {
    if (!a.enabled) return;
    (a.buffer ? buffers : client) = true;
  };
  for (const Array* a : {&vertex_, &normal_, &color_, &secondary_, &fog_, &edge_, &index_}) see(*a);
  for (const Array& a : tex_) see(a);
  for (const Array& a : attrib_) see(a);
  if (client && buffers) return Source::kMixed;
  return client ? Source::kClient : buffers ? Source::kBuffers : Source::kNone;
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
  if (normal_.enabled) {
    const void* p = at(normal_.pointer, i, normal_.stride, 3 * type_size(normal_.type));
    switch (normal_.type) {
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
  if (color_.enabled) {
    const void* p = at(color_.pointer, i, color_.stride, color_.size * type_size(color_.type));
    bool four = color_.size == 4;
    switch (color_.type) {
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
  if (secondary_.enabled) {
    const void* p = at(secondary_.pointer, i, secondary_.stride, 3 * type_size(secondary_.type));
    switch (secondary_.type) {
      case kUBYTE:
        t.glSecondaryColor3ubv(static_cast<const GLubyte*>(p));
        break;
      case kFLOAT:
        t.glSecondaryColor3fv(static_cast<const GLfloat*>(p));
        break;
      case kDOUBLE:
        t.glSecondaryColor3dv(static_cast<const GLdouble*>(p));
        break;
    }
  }
  if (fog_.enabled) {
    const void* p = at(fog_.pointer, i, fog_.stride, type_size(fog_.type));
    if (fog_.type == kFLOAT) t.glFogCoordfv(static_cast<const GLfloat*>(p));
    if (fog_.type == kDOUBLE) t.glFogCoorddv(static_cast<const GLdouble*>(p));
  }
  if (edge_.enabled) t.glEdgeFlagv(at(edge_.pointer, i, edge_.stride, 1));
  for (int u = 0; u < kTextureUnits; ++u) {
    const Array& a = tex_[u];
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
  for (int k = kAttribs - 1; k >= 1; --k) {
    const Array& a = attrib_[k];
    if (!a.enabled || a.type != kFLOAT) continue;
    GLfloat f[4] = {0, 0, 0, 1};
    std::memcpy(f, at(a.pointer, i, a.stride, a.size * 4), a.size * 4);
    t.glVertexAttrib4fv(k, f);
  }
  const Array* v = vertex_.enabled ? &vertex_ : attrib_[0].enabled ? &attrib_[0] : nullptr;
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

void ClientArrays::draw(GLenum mode, GLint first, GLsizei count) {
  Source src = source();
  if (src == Source::kNone || src == Source::kBuffers)
    return next_.glDrawArrays(mode, first, count);
  if (src == Source::kMixed) {
    refuse_mixed("glDrawArrays");
    return;
  }
  if (count <= 0) return;
  out_->glBegin(mode);
  for (GLint i = first; i < first + count; ++i) element(i);
  out_->glEnd();
}

void ClientArrays::draw_indexed(GLenum mode, GLsizei count, GLenum type, const void* indices) {
  Source src = source();
  if (src == Source::kMixed) {
    refuse_mixed("glDrawElements");
    return;
  }
  std::size_t size = type_size(type);
  if (src != Source::kClient) {
    // The vertices are on the server; the indices are an offset into its element buffer,
    // or travel with the draw.
    if (element_buffer_) {
      packer::pack_crDrawElementsOffset(*pk_, mode, count, type,
                                        reinterpret_cast<GLintptr>(indices));
    } else {
      GLsizei bytes = count > 0 ? static_cast<GLsizei>(count * size) : 0;
      packer::pack_crDrawElementsData(*pk_, mode, count, type, bytes, indices);
    }
    return;
  }
  if (element_buffer_) {
    if (!reported_) {
      reported_ = true;
      log_error(
          "glDrawElements: indices in a buffer object with client arrays cannot be sent "
          "through the stream yet; the draw is dropped");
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

void ClientArrays::install(DispatchTable& t, const DispatchTable* out, packer::Packer* pk) {
  out_ = out;
  pk_ = pk;
  next_ = t;
  t.glVertexPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                         self(s)->set(self(s)->vertex_, size, type, stride, p);
                       },
                       this};
  t.glNormalPointer = {[](void* s, GLenum type, GLsizei stride, const void* p) {
                         self(s)->set(self(s)->normal_, 3, type, stride, p);
                       },
                       this};
  t.glColorPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                        self(s)->set(self(s)->color_, size, type, stride, p);
                      },
                      this};
  t.glSecondaryColorPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                                 self(s)->set(self(s)->secondary_, size, type, stride, p);
                               },
                               this};
  t.glFogCoordPointer = {[](void* s, GLenum type, GLsizei stride, const void* p) {
                           self(s)->set(self(s)->fog_, 1, type, stride, p);
                         },
                         this};
  t.glEdgeFlagPointer = {[](void* s, GLsizei stride, const void* p) {
                           self(s)->set(self(s)->edge_, 1, kUBYTE, stride, p);
                         },
                         this};
  t.glTexCoordPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                           auto* c = self(s);
                           c->set(c->tex_[c->client_active_], size, type, stride, p);
                         },
                         this};
  t.glVertexAttribPointer = {[](void* s, GLuint index, GLint size, GLenum type,
                                GLboolean normalized, GLsizei stride, const void* p) {
                               auto* c = self(s);
                               if (index >= kAttribs) return;
                               c->attrib_[index].normalized = normalized;
                               c->set(c->attrib_[index], size, type, stride, p);
                             },
                             this};
  t.glEnableVertexAttribArray = {[](void* s, GLuint index) {
                                   if (index < kAttribs) self(s)->attrib_[index].enabled = true;
                                   self(s)->next_.glEnableVertexAttribArray(index);
                                 },
                                 this};
  t.glDisableVertexAttribArray = {[](void* s, GLuint index) {
                                    if (index < kAttribs) self(s)->attrib_[index].enabled = false;
                                    self(s)->next_.glDisableVertexAttribArray(index);
                                  },
                                  this};
  t.glClientActiveTexture = {[](void* s, GLenum unit) {
                               GLuint u = unit - kTEXTURE0;
                               if (u < kTextureUnits) self(s)->client_active_ = u;
                               self(s)->next_.glClientActiveTexture(unit);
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
  t.glBindBuffer = {[](void* s, GLenum target, GLuint buffer) {
                      if (target == kARRAY_BUFFER) self(s)->array_buffer_ = buffer;
                      if (target == kELEMENT_ARRAY_BUFFER) self(s)->element_buffer_ = buffer;
                      self(s)->next_.glBindBuffer(target, buffer);
                    },
                    this};
  t.glBindBufferARB = {[](void* s, GLenum target, GLuint buffer) {
                         if (target == kARRAY_BUFFER) self(s)->array_buffer_ = buffer;
                         if (target == kELEMENT_ARRAY_BUFFER) self(s)->element_buffer_ = buffer;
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
                        if (src == Source::kMixed) c->refuse_mixed("glArrayElement");
                        if (src != Source::kMixed) c->next_.glArrayElement(i);
                      },
                      this};
  t.glDrawArrays = {
      [](void* s, GLenum mode, GLint first, GLsizei count) { self(s)->draw(mode, first, count); },
      this};
  t.glDrawElements = {[](void* s, GLenum mode, GLsizei count, GLenum type, const void* idx) {
                        self(s)->draw_indexed(mode, count, type, idx);
                      },
                      this};
  t.glDrawRangeElements = {[](void* s, GLenum mode, GLuint, GLuint, GLsizei count, GLenum type,
                              const void* idx) { self(s)->draw_indexed(mode, count, type, idx); },
                           this};
}

}  // namespace tessera::pack
