#pragma once

// What the application side answers without a server, shared by pack and tilesort: object
// names (the client owns them, so every server of a wall uses the same ones), shader sources
// joined into one wire command, debug callbacks kept here.

#include <atomic>
#include <map>
#include <memory>
#include <vector>

#include "pack_functions.h"
#include "sync_objects.h"
#include "tessera/dispatch/tables.h"

namespace tessera::pack {

// The next free names; shared by the threads of a program, so atomic.
struct NameCounters {
  std::atomic<GLuint> list{1}, texture{1}, buffer{1};
};

struct ClientNames {
  PackTarget* target = nullptr;
  NameCounters own;
  NameCounters* counters = &own;  // or the program's, shared by its threads
  // A mapped buffer is memory here (mapped_buffers.cpp): read from the server when mapped
  // for reading, written back when unmapped (or flushed) after a mapping for writing. `out`
  // is the table those round trips and writes go through (the SPU's own).
  const DispatchTable* out = nullptr;
  Refuser* errors = nullptr;  // GL errors found here
  struct Mapping {
    GLuint buffer = 0;  // the buffer object mapped (a deleted one is unmapped with it)
    GLintptr offset = 0;
    GLsizeiptr length = 0;
    GLbitfield access = 0;
    void* pointer = nullptr;          // what the program writes to
    std::vector<unsigned char> data;  // the storage behind `pointer` (empty: the SPU's own)
    // A persistent mapping for writing (GL_MAP_PERSISTENT_BIT and GL_MAP_WRITE_BIT): its
    // changes go to the server as the program draws (persistent_maps.cpp), `sent` holding
    // what the server has of the range.
    std::vector<unsigned char> sent;
    bool persistent_write() const { return (access & 0x40) && (access & 0x2); }
    // The server has the range as `pointer` holds it now.
    void mark_sent() {
      const auto* p = static_cast<const unsigned char*>(pointer);
      sent.assign(p, p + length);
    }
  };
  std::map<GLenum, Mapping> mapped;  // of the buffer bound to each target now
  std::map<GLuint, Mapping> parked;  // of buffers mapped and then unbound, by buffer
  std::map<GLenum, GLuint> bound;    // the buffer bound to each target
  // glBufferStorage's flags as the program gave them, by buffer (persistent_maps.cpp).
  std::map<GLuint, GLbitfield> storage_flags;
  bool internal_write = false;  // a write of this layer's own, never refused
  decltype(DispatchTable::glBufferStorage) pass_buffer_storage{};
  decltype(DispatchTable::glNamedBufferStorage) pass_named_buffer_storage{};
  decltype(DispatchTable::glBufferSubData) pass_checked_sub_data{};
  decltype(DispatchTable::glNamedBufferSubData) pass_checked_named_sub_data{};
  std::vector<std::shared_ptr<void>> flush_entries;  // install_persistent_flush's
  decltype(DispatchTable::glBindBuffer) pass_bind_buffer{};
  decltype(DispatchTable::glDeleteBuffers) pass_delete_buffers{};
  decltype(DispatchTable::glBindBufferBase) pass_bind_buffer_base{};
  decltype(DispatchTable::glBindBufferRange) pass_bind_buffer_range{};
  // A buffer is bound to `target`: its mapping (if any) comes with it, another goes aside.
  void rebind(GLenum target, GLuint buffer);
  decltype(DispatchTable::glGetBufferParameteriv) pass_get_buffer_iv{};
  decltype(DispatchTable::glBufferData) pass_buffer_data{};
  decltype(DispatchTable::glBufferSubData) pass_buffer_sub_data{};
  decltype(DispatchTable::glGetBufferParameteri64v) pass_get_buffer_i64v{};
  // The current context is a core profile, whose GL refuses names it did not make: there
  // glGenTextures and glGenBuffers ask the server (through a wall, every server, which make
  // the same names from the same calls).
  bool core = false;
  decltype(DispatchTable::glGenTextures) server_gen_textures{};
  decltype(DispatchTable::glGenBuffers) server_gen_buffers{};
  // KHR_debug's strings with a length (debug_strings.cpp): the encoders they go on to.
  decltype(DispatchTable::glObjectLabel) pass_object_label{};
  decltype(DispatchTable::glDebugMessageInsert) pass_debug_message_insert{};
  decltype(DispatchTable::glPushDebugGroup) pass_push_debug_group{};
  // The program's debug callback, called with the server's messages (debug_strings.cpp).
  GLDEBUGPROC debug_callback = nullptr;
  const void* debug_user = nullptr;
  bool delivering = false;  // inside a callback: its own GL calls deliver nothing more
  decltype(DispatchTable::glGetError) pass_get_error{};
  decltype(DispatchTable::glGetDebugMessageLog) pass_get_debug_log{};
  SyncObjects own_syncs;
  SyncObjects* syncs = &own_syncs;  // or the program's, shared by its threads
  SyncSlots sync_slots;
};

// GL errors the application side finds itself go to `errors` (the SPU's, which its
// glGetError reports first).
void install_client_side(DispatchTable& t, PackTarget* target, ClientNames* names, Refuser* errors);

// GL's checks of glMapBufferRange's operands and of the target's mapping (GL 4.6, 6.3):
// false once the error is raised. `size` is the buffer's size (<0: unknown, not checked).
bool map_range_allowed(ClientNames* names, GLenum target, GLintptr offset, GLsizeiptr length,
                       GLbitfield access, GLsizeiptr size);
// A mapped range of the buffer bound to `target`, as client memory aligned as
// GL_MIN_MAP_BUFFER_ALIGNMENT says; nullptr (and GL's error) where GL refuses.
void* map_buffer_range(ClientNames* names, GLenum target, GLintptr offset, GLsizeiptr length,
                       GLbitfield access);
GLboolean unmap_buffer(ClientNames* names, GLenum target);
// The mapping state of glGetBufferParameter*v and glGetBufferPointerv (GL_BUFFER_MAPPED,
// _ACCESS, _ACCESS_FLAGS, _MAP_LENGTH, _MAP_OFFSET, _MAP_POINTER) and the program's
// GL_BUFFER_STORAGE_FLAGS: false for other pnames and where the server answers.
bool mapping_value(const ClientNames* names, GLenum target, GLenum pname, GLint64* out);
void install_mapped_buffers(DispatchTable& t, ClientNames* names);
void install_debug_strings(DispatchTable& t, ClientNames* names);
// Immutable storage and persistent mappings (persistent_maps.cpp): glBufferStorage; then,
// installed over every other layer, the commands that use buffer contents send first what
// the program wrote into its persistent mappings.
void install_buffer_storage(DispatchTable& t, ClientNames* names);
void install_persistent_flush(DispatchTable& t, ClientNames* names);
// Sends what changed in the persistent mappings for writing since they were last sent.
void send_persistent_writes(ClientNames* names);
// The debug callback is kept here; the messages the server logged go to it, on the
// program's thread, at its next glGetError or glGetDebugMessageLog.
void install_debug_callback(DispatchTable& t, ClientNames* names);

}  // namespace tessera::pack
