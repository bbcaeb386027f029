// ClientArrays: the instanced and base-vertex draws (GL 3.1 to 4.2, ARB_draw_instanced,
// ARB_draw_elements_base_vertex, ARB_base_instance). A Begin/End expansion has no instances,
// so client arrays always reach the server as scratch buffers of the range the draw reads;
// the draw then runs there as the program made it.

#include <algorithm>

#include "client_arrays.h"
#include "tessera/packer/generated.h"

namespace tessera::pack {
namespace {

ClientArrays* self(void* s) {
  return static_cast<ClientArrays*>(s);
}

}  // namespace

void ClientArrays::upload_for(GLuint lo, GLuint hi, Instancing in) {
  // The vertices GL reads are the indices plus basevertex (GL 4.6, 10.4); a sum below 0
  // reads nothing GL defines, so the upload starts at 0.
  auto shift = [&](GLuint i) -> GLuint {
    std::int64_t v = std::int64_t(i) + in.basevertex;
    return GLuint(std::clamp<std::int64_t>(v, 0, std::int64_t(0xFFFFFFFFu)));
  };
  upload_client_arrays(shift(lo), shift(hi), &in);
}

template <class F>
void ClientArrays::draw_instanced(GLint first, GLsizei count, Instancing in, F&& forward) {
  Source src = source();
  // Inside glBegin/glEnd or from buffers only, the call goes as it is: the server draws it,
  // or says why not. From client arrays, a negative count is GL's error here.
  if (in_begin_ || src == Source::kNone || src == Source::kBuffers) return forward();
  if (negative(count) || negative(first) || negative(in.instances)) return;
  if (count == 0 || in.instances == 0) return;
  upload_for(GLuint(first), GLuint(first) + GLuint(count - 1), in);
  forward();
}

void ClientArrays::draw_indexed_instanced(GLenum mode, GLsizei count, GLenum type,
                                          const void* indices, Instancing in) {
  if (in_begin_) {
    return packer::pack_crDrawElementsInstancedOffset(*pk_, mode, count, type, 0, in.instances,
                                                      in.basevertex, in.baseinstance);
  }
  Source src = source();
  if ((src == Source::kClient || src == Source::kMixed) &&
      (negative(count) || negative(in.instances)))
    return;
  if ((src == Source::kClient || src == Source::kMixed) && count > 0 && in.instances > 0) {
    GLuint lo = 0, hi = 0;
    if (!index_range(count, type, indices, &lo, &hi)) return;
    upload_for(lo, hi, in);
  }
  if (st_.element_buffer) {
    packer::pack_crDrawElementsInstancedOffset(*pk_, mode, count, type,
                                               reinterpret_cast<GLintptr>(indices), in.instances,
                                               in.basevertex, in.baseinstance);
    return;
  }
  // GL_UNSIGNED_BYTE, _SHORT, _INT; another type sends no indices and the server raises
  // GL's GL_INVALID_ENUM.
  std::size_t size = type == 0x1401 ? 1 : type == 0x1403 ? 2 : type == 0x1405 ? 4 : 0;
  GLsizei bytes = count > 0 && size ? static_cast<GLsizei>(std::size_t(count) * size) : 0;
  packer::pack_crDrawElementsInstancedData(*pk_, mode, count, type, in.instances, in.basevertex,
                                           in.baseinstance, bytes, bytes ? indices : nullptr);
}

void ClientArrays::install_instanced(DispatchTable& t) {
  t.glVertexAttribDivisor = {[](void* s, GLuint index, GLuint divisor) {
                               if (index < kAttribs) self(s)->st_.attrib[index].divisor = divisor;
                               self(s)->next_.glVertexAttribDivisor(index, divisor);
                             },
                             this};
  t.glVertexAttribDivisorARB = t.glVertexAttribDivisor;
  t.glDrawArraysInstanced = {[](void* s, GLenum mode, GLint first, GLsizei count, GLsizei n) {
                               self(s)->draw_instanced(first, count, {n, 0, 0}, [&] {
                                 self(s)->next_.glDrawArraysInstanced(mode, first, count, n);
                               });
                             },
                             this};
  t.glDrawArraysInstancedARB = t.glDrawArraysInstanced;
  t.glDrawArraysInstancedEXT = t.glDrawArraysInstanced;
  t.glDrawArraysInstancedBaseInstance = {
      [](void* s, GLenum mode, GLint first, GLsizei count, GLsizei n, GLuint base) {
        self(s)->draw_instanced(first, count, {n, 0, base}, [&] {
          self(s)->next_.glDrawArraysInstancedBaseInstance(mode, first, count, n, base);
        });
      },
      this};
  t.glDrawElementsInstanced = {
      [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLsizei n) {
        self(s)->draw_indexed_instanced(mode, count, type, ix, {n, 0, 0});
      },
      this};
  t.glDrawElementsInstancedARB = t.glDrawElementsInstanced;
  t.glDrawElementsInstancedEXT = t.glDrawElementsInstanced;
  t.glDrawElementsBaseVertex = {
      [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLint base) {
        self(s)->draw_indexed_instanced(mode, count, type, ix, {1, base, 0});
      },
      this};
  // The range is a promise about the indices that GL may use or ignore; the draw is the same.
  t.glDrawRangeElementsBaseVertex = {
      [](void* s, GLenum mode, GLuint, GLuint, GLsizei count, GLenum type, const void* ix,
         GLint base) {
        self(s)->draw_indexed_instanced(mode, count, type, ix, {1, base, 0});
      },
      this};
  t.glDrawElementsInstancedBaseVertex = {
      [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLsizei n, GLint base) {
        self(s)->draw_indexed_instanced(mode, count, type, ix, {n, base, 0});
      },
      this};
  t.glDrawElementsInstancedBaseInstance = {
      [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLsizei n, GLuint base) {
        self(s)->draw_indexed_instanced(mode, count, type, ix, {n, 0, base});
      },
      this};
  t.glDrawElementsInstancedBaseVertexBaseInstance = {
      [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLsizei n,
         GLint basevertex, GLuint baseinstance) {
        self(s)->draw_indexed_instanced(mode, count, type, ix, {n, basevertex, baseinstance});
      },
      this};
  // One draw per range, as GL defines it.
  t.glMultiDrawElementsBaseVertex = {[](void* s, GLenum mode, const GLsizei* count, GLenum type,
                                        const void* const* ix, GLsizei n, const GLint* base) {
                                       for (GLsizei i = 0; count && ix && base && i < n; ++i)
                                         self(s)->out_->glDrawElementsBaseVertex(
                                             mode, count[i], type, ix[i], base[i]);
                                     },
                                     this};
}

}  // namespace tessera::pack
