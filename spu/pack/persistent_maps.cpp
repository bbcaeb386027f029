// Immutable buffer storage and persistent mappings.
//
// A persistent mapping (GL_MAP_PERSISTENT_BIT) stays while the program draws: it writes into
// the mapped memory and draws without unmapping. The mapping is client memory here
// (mapped_buffers.cpp), so what the program wrote must reach the server before a command
// that may use the buffer: before every draw, compute dispatch, copy between buffers,
// glFlush, glFinish, glFenceSync and glMemoryBarrier, the changed bytes of each persistent
// mapping for writing go to the server (from the first to the last changed byte). GL makes a
// non-coherent mapping's writes visible only after such points; a coherent one's are seen
// from the next of them here. The other way, what the GL wrote into a buffer is read into
// its persistent mappings after glFinish and glClientWaitSync, the points at which a program
// may know the GL is done writing.
//
// The server's storage must take those writes although the program need not have asked for
// GL_DYNAMIC_STORAGE_BIT, so the server is always asked for it; the program's flags are kept
// here, answer GL_BUFFER_STORAGE_FLAGS (mapping_value, mapped_buffers.cpp) and refuse the program's
// own glBufferSubData of storage that is not dynamic, as GL does.

#include <cstring>
#include <type_traits>

#include "client_side.h"
#include "tessera/dispatch/command_info.h"

namespace tessera::pack {
namespace {

ClientNames* self(void* s) {
  return static_cast<ClientNames*>(s);
}

constexpr GLenum kINVALID_OPERATION = 0x0502;
constexpr GLbitfield kMapPersistent = 0x40, kDynamicStorage = 0x100;

// Every mapping of `n`, of a bound buffer or parked.
template <class F>
void for_each_mapping(ClientNames* n, F&& f) {
  if (n->mapped.empty() && n->parked.empty()) return;  // the common case
  for (auto& [target, m] : n->mapped) f(m);
  for (auto& [buffer, m] : n->parked) f(m);
}

void send_changes(ClientNames* n, ClientNames::Mapping& m) {
  if (!m.persistent_write() || m.sent.size() != std::size_t(m.length)) return;
  const auto* p = static_cast<const unsigned char*>(m.pointer);
  std::size_t first = 0, last = m.sent.size();
  while (first < last && p[first] == m.sent[first]) ++first;
  if (first == last) return;
  while (last > first && p[last - 1] == m.sent[last - 1]) --last;
  n->internal_write = true;
  n->out->glNamedBufferSubData(m.buffer, m.offset + GLintptr(first), GLsizeiptr(last - first),
                               p + first);
  n->internal_write = false;
  std::memcpy(m.sent.data() + first, p + first, last - first);
}

// Whether the program may write `buffer` with glBufferSubData (GL 4.6, 6.2).
bool sub_data_allowed(ClientNames* n, GLuint buffer) {
  if (n->internal_write) return true;
  auto it = n->storage_flags.find(buffer);
  if (it == n->storage_flags.end() || (it->second & kDynamicStorage)) return true;
  if (n->errors) n->errors->raise(kINVALID_OPERATION);
  return false;
}

void read_back(ClientNames* n, ClientNames::Mapping& m) {
  // Reading a mapping without GL_MAP_READ_BIT is undefined in GL, and programs do it (piglit's
  // bufferstorage-persistent read): Mesa's memory is the buffer's.
  if (!(m.access & kMapPersistent) || m.data.empty()) return;
  n->out->glGetNamedBufferSubData(m.buffer, m.offset, m.length, m.pointer);
  if (m.persistent_write()) m.mark_sent();
}

void read_persistent_mappings(ClientNames* n) {
  for_each_mapping(n, [n](ClientNames::Mapping& m) { read_back(n, m); });
}

template <auto Member, class S>
struct SendsFirst;
template <auto Member, class R, class... A>
struct SendsFirst<Member, Slot<R, A...>> {
  struct Entry {
    ClientNames* names;
    Slot<R, A...> next;
  };
  static R call(void* self, A... a) {
    auto* e = static_cast<Entry*>(self);
    send_persistent_writes(e->names);
    return e->next(a...);
  }
};

// glFinish and glClientWaitSync: the writes go first, and what the GL wrote comes back after.
template <auto Member, class S>
struct ReadsAfter;
template <auto Member, class R, class... A>
struct ReadsAfter<Member, Slot<R, A...>> {
  using Entry = typename SendsFirst<Member, Slot<R, A...>>::Entry;
  static R call(void* self, A... a) {
    auto* e = static_cast<Entry*>(self);
    send_persistent_writes(e->names);
    if constexpr (std::is_void_v<R>) {
      e->next(a...);
      read_persistent_mappings(e->names);
    } else {
      R r = e->next(a...);
      read_persistent_mappings(e->names);
      return r;
    }
  }
};

}  // namespace

void send_persistent_writes(ClientNames* n) {
  for_each_mapping(n, [n](ClientNames::Mapping& m) { send_changes(n, m); });
}

void install_buffer_storage(DispatchTable& t, ClientNames* names) {
  names->pass_buffer_storage = t.glBufferStorage;
  t.glBufferStorage = {
      [](void* s, GLenum target, GLsizeiptr size, const void* data, GLbitfield flags) {
        ClientNames* n = self(s);
        if (GLuint b = n->bound[target]) n->storage_flags[b] = flags;
        n->pass_buffer_storage(target, size, data, flags | kDynamicStorage);
      },
      names};
  names->pass_named_buffer_storage = t.glNamedBufferStorage;
  t.glNamedBufferStorage = {
      [](void* s, GLuint buffer, GLsizeiptr size, const void* data, GLbitfield flags) {
        ClientNames* n = self(s);
        if (buffer) n->storage_flags[buffer] = flags;
        n->pass_named_buffer_storage(buffer, size, data, flags | kDynamicStorage);
      },
      names};
  names->pass_checked_sub_data = t.glBufferSubData;
  t.glBufferSubData = {
      [](void* s, GLenum target, GLintptr offset, GLsizeiptr size, const void* data) {
        ClientNames* n = self(s);
        if (sub_data_allowed(n, n->bound[target]))
          n->pass_checked_sub_data(target, offset, size, data);
      },
      names};
  t.glBufferSubDataARB = t.glBufferSubData;
  names->pass_checked_named_sub_data = t.glNamedBufferSubData;
  t.glNamedBufferSubData = {
      [](void* s, GLuint buffer, GLintptr offset, GLsizeiptr size, const void* data) {
        ClientNames* n = self(s);
        if (sub_data_allowed(n, buffer)) n->pass_checked_named_sub_data(buffer, offset, size, data);
      },
      names};
}

void install_persistent_flush(DispatchTable& t, ClientNames* names) {
// A refused command stays refused (and counted so in docs/commands.md): nothing to send for.
#define TESSERA_WRAP(kind, name)                                                                  \
  if (!Refuser::refuses(t,                                                                        \
                        std::size_t(reinterpret_cast<const RawSlot*>(&t.name) - raw_slots(t)))) { \
    using W = kind<&DispatchTable::name, decltype(t.name)>;                                       \
    using E = SendsFirst<&DispatchTable::name, decltype(t.name)>::Entry;                          \
    names->flush_entries.push_back(std::make_shared<E>(E{names, t.name}));                        \
    t.name = {&W::call, names->flush_entries.back().get()};                                       \
  }
#define TESSERA_SENDS_FIRST(name) TESSERA_WRAP(SendsFirst, name)
  TESSERA_SENDS_FIRST(glDrawArrays)
  TESSERA_SENDS_FIRST(glDrawArraysEXT)
  TESSERA_SENDS_FIRST(glDrawElements)
  TESSERA_SENDS_FIRST(glDrawRangeElements)
  TESSERA_SENDS_FIRST(glMultiDrawArrays)
  TESSERA_SENDS_FIRST(glMultiDrawElements)
  TESSERA_SENDS_FIRST(glDrawArraysInstanced)
  TESSERA_SENDS_FIRST(glDrawArraysInstancedARB)
  TESSERA_SENDS_FIRST(glDrawElementsInstanced)
  TESSERA_SENDS_FIRST(glDrawElementsInstancedARB)
  TESSERA_SENDS_FIRST(glDrawArraysInstancedBaseInstance)
  TESSERA_SENDS_FIRST(glDrawElementsBaseVertex)
  TESSERA_SENDS_FIRST(glDrawRangeElementsBaseVertex)
  TESSERA_SENDS_FIRST(glDrawElementsInstancedBaseVertex)
  TESSERA_SENDS_FIRST(glDrawElementsInstancedBaseInstance)
  TESSERA_SENDS_FIRST(glDrawElementsInstancedBaseVertexBaseInstance)
  TESSERA_SENDS_FIRST(glMultiDrawElementsBaseVertex)
  TESSERA_SENDS_FIRST(glDrawArraysIndirect)
  TESSERA_SENDS_FIRST(glDrawElementsIndirect)
  TESSERA_SENDS_FIRST(glMultiDrawArraysIndirect)
  TESSERA_SENDS_FIRST(glMultiDrawElementsIndirect)
  TESSERA_SENDS_FIRST(glDrawTransformFeedback)
  TESSERA_SENDS_FIRST(glDispatchCompute)
  TESSERA_SENDS_FIRST(glDispatchComputeIndirect)
  TESSERA_SENDS_FIRST(glBegin)
  TESSERA_SENDS_FIRST(glCallList)
  TESSERA_SENDS_FIRST(glCallLists)
  TESSERA_SENDS_FIRST(glCopyBufferSubData)
  TESSERA_SENDS_FIRST(glCopyNamedBufferSubData)
  TESSERA_SENDS_FIRST(glFlush)
  TESSERA_WRAP(ReadsAfter, glFinish)
  TESSERA_WRAP(ReadsAfter, glClientWaitSync)
  TESSERA_SENDS_FIRST(glFenceSync)
  TESSERA_SENDS_FIRST(glMemoryBarrier)
#undef TESSERA_SENDS_FIRST
#undef TESSERA_WRAP
}

}  // namespace tessera::pack
