// KHR_debug's strings (object labels, inserted messages, debug group messages) come with a
// length, or -1 for a NUL-terminated string. The length travels counted: the server never
// measures a string in its own buffer (codec::counted_chars).
//
// Debug messages: GL makes them on the server, which logs them (it has no callback). With a
// callback set, the client empties that log into the callback at the program's glGetError
// and glGetDebugMessageLog: so a program sees its messages after the call that caused them
// and before it asks about errors, on its own thread, and the log the program reads is
// empty, as GL's is with a callback. Each delivery costs a round trip per message and one
// more; without a callback nothing is asked.

#include <cstring>

#include "client_side.h"

namespace tessera::pack {
namespace {

ClientNames* self(void* s) {
  return static_cast<ClientNames*>(s);
}

// Mesa's GL_MAX_DEBUG_MESSAGE_LENGTH: no message is longer.
constexpr GLsizei kMaxMessage = 4096;

// The server's logged messages, each to the callback (GL's log gives lengths with the NUL).
void deliver(ClientNames* n) {
  if (!n->debug_callback || n->delivering) return;
  n->delivering = true;
  GLchar text[kMaxMessage];
  for (int k = 0; k < 1024; ++k) {  // Mesa logs at most 10; a bound all the same
    GLenum source = 0, type = 0, severity = 0;
    GLuint id = 0;
    GLsizei length = 0;
    if (!n->pass_get_debug_log(1, kMaxMessage, &source, &type, &id, &severity, &length, text))
      break;
    GLsizei chars = length > 0 && length <= kMaxMessage ? length - 1 : 0;
    text[chars] = 0;
    n->debug_callback(source, type, id, severity, chars, text, const_cast<void*>(n->debug_user));
  }
  n->delivering = false;
}

GLsizei counted(const GLchar* s, GLsizei length) {
  if (!s) return 0;
  return length < 0 ? static_cast<GLsizei>(std::strlen(s)) : length;
}

}  // namespace

void install_debug_strings(DispatchTable& t, ClientNames* names) {
  names->pass_object_label = t.glObjectLabel;
  names->pass_debug_message_insert = t.glDebugMessageInsert;
  names->pass_push_debug_group = t.glPushDebugGroup;
  t.glObjectLabel = {
      [](void* s, GLenum identifier, GLuint name, GLsizei length, const GLchar* label) {
        // A NULL label removes the label, whatever the length says.
        self(s)->pass_object_label(identifier, name, counted(label, length), label);
      },
      names};
  t.glDebugMessageInsert = {[](void* s, GLenum source, GLenum type, GLuint id, GLenum severity,
                               GLsizei length, const GLchar* buf) {
                              self(s)->pass_debug_message_insert(source, type, id, severity,
                                                                 counted(buf, length), buf);
                            },
                            names};
  t.glPushDebugGroup = {
      [](void* s, GLenum source, GLuint id, GLsizei length, const GLchar* message) {
        self(s)->pass_push_debug_group(source, id, counted(message, length), message);
      },
      names};
  t.glObjectLabelKHR = t.glObjectLabel;
  t.glDebugMessageInsertKHR = t.glDebugMessageInsert;
  t.glDebugMessageInsertARB = t.glDebugMessageInsert;
  t.glPushDebugGroupKHR = t.glPushDebugGroup;
}

void install_debug_callback(DispatchTable& t, ClientNames* names) {
  names->pass_get_error = t.glGetError;
  names->pass_get_debug_log = t.glGetDebugMessageLog;
  auto keep = [](void* s, GLDEBUGPROC callback, const void* user) {
    ClientNames* n = self(s);
    deliver(n);  // what came before goes to the callback it came under
    n->debug_callback = callback;
    n->debug_user = user;
  };
  t.glDebugMessageCallback = {keep, names};
  t.glDebugMessageCallbackARB = {keep, names};
  t.glDebugMessageCallbackKHR = {keep, names};
  t.glGetError = {[](void* s) -> GLenum {
                    deliver(self(s));
                    return self(s)->pass_get_error();
                  },
                  names};
  auto get_log = [](void* s, GLuint count, GLsizei size, GLenum* sources, GLenum* types,
                    GLuint* ids, GLenum* severities, GLsizei* lengths, GLchar* log) -> GLuint {
    ClientNames* n = self(s);
    if (!n->debug_callback || n->delivering)
      return n->pass_get_debug_log(count, size, sources, types, ids, severities, lengths, log);
    deliver(n);
    return 0;
  };
  t.glGetDebugMessageLog = {get_log, names};
  t.glGetDebugMessageLogARB = {get_log, names};
  t.glGetDebugMessageLogKHR = {get_log, names};
}

}  // namespace tessera::pack
