#pragma once

// Sync objects (GL 3.2, ARB_sync) as client handles. A GLsync is a pointer, which cannot
// cross the wire, and a server runs its stream in order, so a fence needs no server object:
// it is signalled once the commands before it are done, which a glFinish round trip shows.
// glWaitSync orders nothing a single stream does not already order.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include "tessera/dispatch/command_info.h"
#include "tessera/dispatch/tables.h"

namespace tessera::pack {

// The program's sync objects: shared by its threads and contexts, as GL shares them.
class SyncObjects {
 public:
  // Each call names the table a glFinish round trip goes through (the calling thread's) and
  // where its GL errors go.
  struct Caller {
    const DispatchTable* out;
    Refuser* errors;
  };
  GLsync fence(const Caller& c, GLenum condition, GLbitfield flags);
  GLenum client_wait(const Caller& c, GLsync s, GLbitfield flags, GLuint64 timeout);
  void wait(const Caller& c, GLsync s, GLbitfield flags, GLuint64 timeout);
  void remove(const Caller& c, GLsync s);
  GLboolean is(GLsync s);
  void get(const Caller& c, GLsync s, GLenum pname, GLsizei count, GLsizei* length, GLint* values);
  // KHR_debug's labels of sync objects (glObjectPtrLabel, glGetObjectPtrLabel), kept here
  // with the handles they name.
  void set_label(const Caller& c, const void* ptr, GLsizei length, const GLchar* label);
  void get_label(const Caller& c, const void* ptr, GLsizei size, GLsizei* length, GLchar* label);

 private:
  // Makes every fence made so far signalled: the server has done everything before them.
  void finish_locked(const Caller& c);
  bool live_locked(GLsync s) const { return fences_.count(key(s)) != 0; }
  static std::uintptr_t key(GLsync s) { return reinterpret_cast<std::uintptr_t>(s); }

  std::mutex mutex_;
  std::uintptr_t next_ = 1;
  std::map<std::uintptr_t, bool> fences_;  // handle -> signalled
  std::map<std::uintptr_t, std::string> labels_;
};

// The sync-object slots of one dispatch table.
class SyncSlots {
 public:
  void install(DispatchTable& t, SyncObjects* objects, const DispatchTable* out, Refuser* errors);

 private:
  SyncObjects* objects_ = nullptr;
  SyncObjects::Caller caller_{};
};

}  // namespace tessera::pack
