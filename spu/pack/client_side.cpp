#include "client_side.h"

#include <cstring>
#include <string>

#include "client_queries.h"
#include "tessera/packer/generated.h"

namespace tessera::pack {
namespace {
ClientNames* self(void* s) {
  return static_cast<ClientNames*>(s);
}

void uniform_data(const DispatchTable* out, GLuint program, GLint location, GLenum type,
                  void* params, std::size_t elem) {
  GLuint words[32] = {};
  GLint n = out->crGetUniformData(program, location, type, words);
  if (n > 0 && n <= 16 && params) std::memcpy(params, words, std::size_t(n) * elem);
}
}  // namespace

constexpr GLbitfield kMapRead = 0x1, kMapWrite = 0x2, kInvalidateRange = 0x4,
                     kInvalidateBuffer = 0x8;

void* map_buffer_range(ClientNames* n, GLenum target, GLintptr offset, GLsizeiptr length,
                       GLbitfield access) {
  if (offset < 0 || length <= 0 || n->mapped.count(target)) return nullptr;  // GL's errors
  ClientNames::Mapping& m = n->mapped[target];
  m.offset = offset;
  m.write = access & kMapWrite;
  m.data.assign(std::size_t(length), 0);
  if ((access & kMapRead) && !(access & (kInvalidateRange | kInvalidateBuffer)))
    n->out->glGetBufferSubData(target, offset, length, m.data.data());
  return m.data.data();
}

GLboolean unmap_buffer(ClientNames* n, GLenum target) {
  auto it = n->mapped.find(target);
  if (it == n->mapped.end()) return 0;
  ClientNames::Mapping m = std::move(it->second);
  n->mapped.erase(it);
  if (m.write) n->out->glBufferSubData(target, m.offset, GLsizeiptr(m.data.size()), m.data.data());
  return 1;
}

void install_client_side(DispatchTable& t, PackTarget* target, ClientNames* names,
                         Refuser* errors) {
  names->target = target;
  names->out = &t;
  names->sync_slots.install(t, names->syncs, &t, errors);
  install_client_queries(t, &t);
  t.glMapBufferRange = {
      [](void* s, GLenum target, GLintptr offset, GLsizeiptr length, GLbitfield access) -> void* {
        return map_buffer_range(self(s), target, offset, length, access);
      },
      names};
  auto map_whole = [](void* s, GLenum target, GLenum access) -> void* {
    GLint size = 0;
    self(s)->out->glGetBufferParameteriv(target, 0x8764, &size);  // GL_BUFFER_SIZE
    GLbitfield bits = access == 0x88B8   ? kMapRead               // GL_READ_ONLY
                      : access == 0x88B9 ? kMapWrite              // GL_WRITE_ONLY
                                         : kMapRead | kMapWrite;  // GL_READ_WRITE
    return map_buffer_range(self(s), target, 0, size, bits);
  };
  t.glMapBuffer = {map_whole, names};
  t.glMapBufferARB = {map_whole, names};
  auto unmap = [](void* s, GLenum target) -> GLboolean { return unmap_buffer(self(s), target); };
  t.glUnmapBuffer = {unmap, names};
  t.glUnmapBufferARB = {unmap, names};
  // What was written goes back whole at unmap.
  t.glFlushMappedBufferRange = {[](void*, GLenum, GLintptr, GLsizeiptr) {}, names};
  // The client owns object names (DESIGN decision 7): no round trip, and every server of a
  // wall will use the same names. The compatibility profile accepts names it did not hand
  // out itself.
  t.glGenLists = {[](void* s, GLsizei n) -> GLuint {
                    if (n <= 0) return 0;
                    return self(s)->counters->list.fetch_add(static_cast<GLuint>(n));
                  },
                  names};
  names->server_gen_textures = t.glGenTextures;
  names->server_gen_buffers = t.glGenBuffers;
  t.glGenTextures = {[](void* s, GLsizei n, GLuint* out) {
                       if (self(s)->core) return self(s)->server_gen_textures(n, out);
                       for (GLsizei i = 0; i < n; ++i) out[i] = self(s)->counters->texture++;
                     },
                     names};
  t.glGenBuffers = {[](void* s, GLsizei n, GLuint* out) {
                      if (self(s)->core) return self(s)->server_gen_buffers(n, out);
                      for (GLsizei i = 0; i < n; ++i) out[i] = self(s)->counters->buffer++;
                    },
                    names};
  // The strings go as one block of NUL-terminated strings (crShaderSource).
  t.glShaderSource = {[](void* s, GLuint shader, GLsizei count, const GLchar* const* strings,
                         const GLint* lengths) {
                        std::string joined;
                        for (GLsizei i = 0; strings && i < count; ++i) {
                          if (!strings[i]) continue;
                          if (lengths && lengths[i] >= 0)
                            joined.append(strings[i], static_cast<std::size_t>(lengths[i]));
                          else
                            joined.append(strings[i]);
                          joined.push_back('\0');
                        }
                        packer::pack_crShaderSource(self(s)->target->packer(), shader, count,
                                                    static_cast<GLsizei>(joined.size()),
                                                    joined.data());
                      },
                      names};
  // glGetUniform*v: the server says how many components the uniform has (its type decides),
  // and only those are written into the program's memory.
  t.glGetUniformfv = {[](void* s, GLuint program, GLint location, GLfloat* params) {
                        uniform_data(self(s)->out, program, location, 0x1406, params, 4);
                      },
                      names};
  t.glGetUniformiv = {[](void* s, GLuint program, GLint location, GLint* params) {
                        uniform_data(self(s)->out, program, location, 0x1404, params, 4);
                      },
                      names};
  t.glGetUniformfvARB = t.glGetUniformfv;
  t.glGetUniformivARB = t.glGetUniformiv;
  t.glGetUniformuiv = {[](void* s, GLuint program, GLint location, GLuint* params) {
                         uniform_data(self(s)->out, program, location, 0x1405, params, 4);
                       },
                       names};
  t.glGetUniformdv = {[](void* s, GLuint program, GLint location, GLdouble* params) {
                        uniform_data(self(s)->out, program, location, 0x140A, params, 8);
                      },
                      names};
  // A callback is a pointer into this process: it stays here. The server's debug messages
  // do not come back over the stream yet, so it is never called; glGetError still reports
  // the server's errors.
  auto keep_callback = [](void*, GLDEBUGPROC, const void*) {};
  t.glDebugMessageCallback = {keep_callback, names};
  t.glDebugMessageCallbackARB = {keep_callback, names};
  t.glDebugMessageCallbackKHR = {keep_callback, names};
}

}  // namespace tessera::pack
