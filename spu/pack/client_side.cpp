#include "client_side.h"

#include <string>

#include "tessera/packer/generated.h"

namespace tessera::pack {
namespace {
ClientNames* self(void* s) {
  return static_cast<ClientNames*>(s);
}
}  // namespace

void install_client_side(DispatchTable& t, PackTarget* target, ClientNames* names) {
  names->target = target;
  // The client owns object names (DESIGN decision 7): no round trip, and every server of a
  // wall will use the same names. The compatibility profile accepts names it did not hand
  // out itself.
  t.glGenLists = {[](void* s, GLsizei n) -> GLuint {
                    if (n <= 0) return 0;
                    GLuint first = self(s)->next_list;
                    self(s)->next_list += static_cast<GLuint>(n);
                    return first;
                  },
                  names};
  t.glGenTextures = {[](void* s, GLsizei n, GLuint* out) {
                       for (GLsizei i = 0; i < n; ++i) out[i] = self(s)->next_texture++;
                     },
                     names};
  t.glGenBuffers = {[](void* s, GLsizei n, GLuint* out) {
                      for (GLsizei i = 0; i < n; ++i) out[i] = self(s)->next_buffer++;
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
  // A callback is a pointer into this process: it stays here. The server's debug messages
  // do not come back over the stream yet, so it is never called; glGetError still reports
  // the server's errors.
  auto keep_callback = [](void*, GLDEBUGPROC, const void*) {};
  t.glDebugMessageCallback = {keep_callback, names};
  t.glDebugMessageCallbackARB = {keep_callback, names};
  t.glDebugMessageCallbackKHR = {keep_callback, names};
}

}  // namespace tessera::pack
