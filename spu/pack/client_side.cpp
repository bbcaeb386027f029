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

void install_client_side(DispatchTable& t, PackTarget* target, ClientNames* names,
                         Refuser* errors) {
  names->target = target;
  names->out = &t;
  names->errors = errors;
  names->sync_slots.install(t, names->syncs, &t, errors);
  install_client_queries(t, &t);
  install_mapped_buffers(t, names);
  install_buffer_storage(t, names);
  install_debug_strings(t, names);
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
  // The extension names too: names from the server's own counter would meet the client's.
  t.glGenBuffersARB = t.glGenBuffers;
  t.glGenTexturesEXT = t.glGenTextures;
  // The strings go as one block of NUL-terminated strings (crShaderSource).
  // GL reads the strings only for a shader that exists (it checks the name first), so they
  // are read here only then: a program may pass anything with a name GL refuses. The server
  // raises that error for a call with no strings.
  t.glShaderSource = {[](void* s, GLuint shader, GLsizei count, const GLchar* const* strings,
                         const GLint* lengths) {
                        ClientNames* n = self(s);
                        std::string joined;
                        if (count > 0 && !n->out->glIsShader(shader)) count = 0;
                        if (count > 0 && !strings) return n->errors->raise(0x0501);
                        for (GLsizei i = 0; i < count; ++i)
                          if (!strings[i]) return n->errors->raise(0x0502);
                        for (GLsizei i = 0; i < count; ++i) {
                          if (lengths && lengths[i] >= 0)
                            joined.append(strings[i], static_cast<std::size_t>(lengths[i]));
                          else
                            joined.append(strings[i]);
                          joined.push_back('\0');
                        }
                        packer::pack_crShaderSource(n->target->packer(), shader, count,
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
  // A callback is a pointer into this process: it stays here, and the server's messages
  // come to it (debug_strings.cpp).
  install_debug_callback(t, names);
}

}  // namespace tessera::pack
