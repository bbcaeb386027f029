// Mapped buffers as client memory (client_side.h): the program's pointer is into storage
// here, filled from the server when the mapping reads and sent back when it writes. GL's
// errors of a mapping are found here, with the buffer's size asked of the server; the
// mapping state queries are answered here, since the server's buffer is never mapped.

#include <algorithm>
#include <cstring>

#include "client_side.h"

namespace tessera::pack {
namespace {

ClientNames* self(void* s) {
  return static_cast<ClientNames*>(s);
}

constexpr GLenum kINVALID_ENUM = 0x0500, kINVALID_VALUE = 0x0501, kINVALID_OPERATION = 0x0502;
constexpr GLbitfield kMapRead = 0x1, kMapWrite = 0x2, kInvalidateRange = 0x4,
                     kInvalidateBuffer = 0x8, kFlushExplicit = 0x10, kUnsynchronized = 0x20;
constexpr GLenum kBUFFER_SIZE = 0x8764, kBUFFER_ACCESS = 0x88BB, kBUFFER_MAPPED = 0x88BC,
                 kBUFFER_MAP_POINTER = 0x88BD, kBUFFER_ACCESS_FLAGS = 0x911F,
                 kBUFFER_MAP_LENGTH = 0x9120, kBUFFER_MAP_OFFSET = 0x9121,
                 kBUFFER_STORAGE_FLAGS = 0x8220;
constexpr GLenum kREAD_ONLY = 0x88B8, kWRITE_ONLY = 0x88B9, kREAD_WRITE = 0x88BA;
// GL_MIN_MAP_BUFFER_ALIGNMENT (Mesa's 64): a pointer minus its offset is a multiple of it.
constexpr std::size_t kAlignment = 64;

bool raise(ClientNames* n, GLenum e) {
  if (n->errors) n->errors->raise(e);
  return false;
}

// The buffer's size, asked of the server: there a target GL refuses or one with no buffer
// bound raises the error GL would, and nothing is written (-1 stays).
GLsizeiptr buffer_size(ClientNames* n, GLenum target) {
  GLint64 size = -1;
  n->out->glGetBufferParameteri64v(target, kBUFFER_SIZE, &size);
  return GLsizeiptr(size);
}

}  // namespace

bool map_range_allowed(ClientNames* n, GLenum target, GLintptr offset, GLsizeiptr length,
                       GLbitfield access, GLsizeiptr size) {
  if (offset < 0 || length < 0) return raise(n, kINVALID_VALUE);
  if (length == 0) return raise(n, kINVALID_OPERATION);
  // The bits of GL 4.4 (up to GL_MAP_COHERENT_BIT); a persistent mapping is kept as any other.
  if (access & ~GLbitfield(0xFF)) return raise(n, kINVALID_VALUE);
  if (!(access & (kMapRead | kMapWrite))) return raise(n, kINVALID_OPERATION);
  if ((access & kMapRead) && (access & (kInvalidateRange | kInvalidateBuffer | kUnsynchronized)))
    return raise(n, kINVALID_OPERATION);
  if ((access & kFlushExplicit) && !(access & kMapWrite)) return raise(n, kINVALID_OPERATION);
  if (size >= 0 && offset + length > size) return raise(n, kINVALID_VALUE);
  if (n->mapped.count(target)) return raise(n, kINVALID_OPERATION);
  return true;
}

void* map_buffer_range(ClientNames* n, GLenum target, GLintptr offset, GLsizeiptr length,
                       GLbitfield access) {
  GLsizeiptr size = buffer_size(n, target);
  if (size < 0) return nullptr;  // the server raised GL's error
  if (!map_range_allowed(n, target, offset, length, access, size)) return nullptr;
  ClientNames::Mapping& m = n->mapped[target];
  m.buffer = n->bound[target];
  m.offset = offset;
  m.length = length;
  m.access = access;
  m.data.assign(std::size_t(length) + kAlignment, 0);
  auto base = reinterpret_cast<std::uintptr_t>(m.data.data());
  std::size_t skip =
      (std::size_t(offset) % kAlignment + kAlignment - base % kAlignment) % kAlignment;
  m.pointer = m.data.data() + skip;
  // Without invalidation the bytes the program does not write keep their values, and the
  // whole range goes back at unmap: a write-only mapping reads them first too.
  if (!(access & (kInvalidateRange | kInvalidateBuffer)))
    n->out->glGetBufferSubData(target, offset, length, m.pointer);
  if (m.persistent_write()) m.mark_sent();
  return m.pointer;
}

GLboolean unmap_buffer(ClientNames* n, GLenum target) {
  auto it = n->mapped.find(target);
  if (it == n->mapped.end()) return raise(n, kINVALID_OPERATION), GLboolean(0);
  ClientNames::Mapping m = std::move(it->second);
  n->mapped.erase(it);
  // With GL_MAP_FLUSH_EXPLICIT_BIT only the flushed ranges are defined: they went already.
  if ((m.access & kMapWrite) && !(m.access & kFlushExplicit) && !m.data.empty()) {
    n->internal_write = true;
    n->out->glBufferSubData(target, m.offset, m.length, m.pointer);
    n->internal_write = false;
  }
  return 1;
}

bool mapping_value(const ClientNames* n, GLenum target, GLenum pname, GLint64* out) {
  auto it = n->mapped.find(target);
  const ClientNames::Mapping* m = it == n->mapped.end() ? nullptr : &it->second;
  switch (pname) {
    case kBUFFER_MAPPED:
      *out = m ? 1 : 0;
      return true;
    case kBUFFER_ACCESS_FLAGS:
      if (!m) return false;  // the server's (unmapped) answer
      *out = GLint64(m->access);
      return true;
    case kBUFFER_ACCESS:
      if (!m) return false;
      *out = (m->access & (kMapRead | kMapWrite)) == (kMapRead | kMapWrite) ? kREAD_WRITE
             : (m->access & kMapWrite)                                      ? kWRITE_ONLY
                                                                            : kREAD_ONLY;
      return true;
    case kBUFFER_MAP_LENGTH:
      *out = m ? GLint64(m->length) : 0;
      return true;
    case kBUFFER_MAP_OFFSET:
      *out = m ? GLint64(m->offset) : 0;
      return true;
    case kBUFFER_STORAGE_FLAGS: {
      // The program's, not the server's, which has GL_DYNAMIC_STORAGE_BIT too
      // (persistent_maps.cpp); a buffer without glBufferStorage here is the server's to answer.
      auto b = n->bound.find(target);
      auto f = b == n->bound.end() ? n->storage_flags.end() : n->storage_flags.find(b->second);
      if (f == n->storage_flags.end()) return false;
      *out = GLint64(f->second);
      return true;
    }
  }
  return false;
}

// A message carries at most 256 MiB (net::ConnectionOptions::max_message_length): a larger
// upload goes as storage without data and then pieces of this size, which GL defines to be
// the same buffer contents.
constexpr GLsizeiptr kUploadPiece = GLsizeiptr(32) << 20;

void ClientNames::rebind(GLenum target, GLuint buffer) {
  GLuint& now = bound[target];
  if (now == buffer) return;
  if (auto it = mapped.find(target); it != mapped.end()) {
    parked[it->second.buffer] = std::move(it->second);
    mapped.erase(it);
  }
  now = buffer;
  if (auto it = parked.find(buffer); buffer && it != parked.end()) {
    mapped[target] = std::move(it->second);
    parked.erase(it);
  }
}

void install_mapped_buffers(DispatchTable& t, ClientNames* names) {
  // Mappings belong to buffer objects: followed through bindings and deletions (a deleted
  // buffer is unmapped, its data dropped, as GL does).
  names->pass_bind_buffer = t.glBindBuffer;
  t.glBindBuffer = {[](void* s, GLenum target, GLuint buffer) {
                      self(s)->rebind(target, buffer);
                      self(s)->pass_bind_buffer(target, buffer);
                    },
                    names};
  t.glBindBufferARB = t.glBindBuffer;
  names->pass_bind_buffer_base = t.glBindBufferBase;
  t.glBindBufferBase = {[](void* s, GLenum target, GLuint index, GLuint buffer) {
                          self(s)->rebind(target, buffer);
                          self(s)->pass_bind_buffer_base(target, index, buffer);
                        },
                        names};
  names->pass_bind_buffer_range = t.glBindBufferRange;
  t.glBindBufferRange = {
      [](void* s, GLenum target, GLuint index, GLuint buffer, GLintptr offset, GLsizeiptr size) {
        self(s)->rebind(target, buffer);
        self(s)->pass_bind_buffer_range(target, index, buffer, offset, size);
      },
      names};
  names->pass_delete_buffers = t.glDeleteBuffers;
  t.glDeleteBuffers = {[](void* s, GLsizei count, const GLuint* buffers) {
                         ClientNames* n = self(s);
                         for (GLsizei i = 0; buffers && i < count; ++i) {
                           if (!buffers[i]) continue;
                           n->parked.erase(buffers[i]);
                           n->storage_flags.erase(buffers[i]);
                           for (auto it = n->mapped.begin(); it != n->mapped.end();)
                             it = it->second.buffer == buffers[i] ? n->mapped.erase(it) : ++it;
                           for (auto& [target, b] : n->bound)
                             if (b == buffers[i]) b = 0;
                         }
                         n->pass_delete_buffers(count, buffers);
                       },
                       names};
  t.glDeleteBuffersARB = t.glDeleteBuffers;
  names->pass_buffer_data = t.glBufferData;
  names->pass_buffer_sub_data = t.glBufferSubData;
  t.glBufferData = {[](void* s, GLenum target, GLsizeiptr size, const void* data, GLenum usage) {
                      ClientNames* n = self(s);
                      if (!data || size <= kUploadPiece)
                        return n->pass_buffer_data(target, size, data, usage);
                      n->pass_buffer_data(target, size, nullptr, usage);
                      n->out->glBufferSubData(target, 0, size, data);
                    },
                    names};
  t.glBufferSubData = {
      [](void* s, GLenum target, GLintptr offset, GLsizeiptr size, const void* data) {
        ClientNames* n = self(s);
        if (!data || size <= kUploadPiece || offset < 0)
          return n->pass_buffer_sub_data(target, offset, size, data);
        const auto* p = static_cast<const unsigned char*>(data);
        for (GLsizeiptr at = 0; at < size; at += kUploadPiece)
          n->pass_buffer_sub_data(target, offset + at, std::min(kUploadPiece, size - at), p + at);
      },
      names};
  t.glBufferDataARB = t.glBufferData;
  t.glBufferSubDataARB = t.glBufferSubData;
  t.glMapBufferRange = {
      [](void* s, GLenum target, GLintptr offset, GLsizeiptr length, GLbitfield access) -> void* {
        return map_buffer_range(self(s), target, offset, length, access);
      },
      names};
  auto map_whole = [](void* s, GLenum target, GLenum access) -> void* {
    GLbitfield bits = access == kREAD_ONLY    ? kMapRead
                      : access == kWRITE_ONLY ? kMapWrite
                      : access == kREAD_WRITE ? kMapRead | kMapWrite
                                              : 0;
    if (!bits) return raise(self(s), kINVALID_ENUM), nullptr;
    GLsizeiptr size = buffer_size(self(s), target);
    if (size < 0) return nullptr;
    if (self(s)->mapped.count(target)) return raise(self(s), kINVALID_OPERATION), nullptr;
    // A buffer of no bytes maps (to a pointer GL does not let the program use).
    if (size == 0) {
      ClientNames::Mapping& m = self(s)->mapped[target];
      m.buffer = self(s)->bound[target];
      m.access = bits;
      m.data.assign(kAlignment, 0);
      m.pointer = m.data.data();
      return m.pointer;
    }
    return map_buffer_range(self(s), target, 0, size, bits);
  };
  t.glMapBuffer = {map_whole, names};
  t.glMapBufferARB = {map_whole, names};
  auto unmap = [](void* s, GLenum target) -> GLboolean { return unmap_buffer(self(s), target); };
  t.glUnmapBuffer = {unmap, names};
  t.glUnmapBufferARB = {unmap, names};
  // An explicit flush sends its range now (GL 4.6, 6.3.1): the rest stays undefined.
  t.glFlushMappedBufferRange = {
      [](void* s, GLenum target, GLintptr offset, GLsizeiptr length) {
        ClientNames* n = self(s);
        auto it = n->mapped.find(target);
        if (it == n->mapped.end() || !(it->second.access & kFlushExplicit))
          return void(raise(n, kINVALID_OPERATION));
        ClientNames::Mapping& m = it->second;
        if (offset < 0 || length < 0 || offset + length > m.length)
          return void(raise(n, kINVALID_VALUE));
        if (length > 0 && !m.data.empty()) {
          n->internal_write = true;
          n->out->glBufferSubData(target, m.offset + offset, length,
                                  static_cast<unsigned char*>(m.pointer) + offset);
          n->internal_write = false;
        }
      },
      names};
  // The mapping's state is here; the rest of each query is the server's.
  auto get_iv = [](void* s, GLenum target, GLenum pname, GLint* out) {
    GLint64 v;
    if (out && mapping_value(self(s), target, pname, &v)) return void(*out = GLint(v));
    self(s)->pass_get_buffer_iv(target, pname, out);
  };
  names->pass_get_buffer_iv = t.glGetBufferParameteriv;
  t.glGetBufferParameteriv = {get_iv, names};
  t.glGetBufferParameterivARB = t.glGetBufferParameteriv;
  names->pass_get_buffer_i64v = t.glGetBufferParameteri64v;
  t.glGetBufferParameteri64v = {[](void* s, GLenum target, GLenum pname, GLint64* out) {
                                  if (out && mapping_value(self(s), target, pname, out)) return;
                                  self(s)->pass_get_buffer_i64v(target, pname, out);
                                },
                                names};
  t.glGetBufferPointerv = {[](void* s, GLenum target, GLenum pname, void** out) {
                             ClientNames* n = self(s);
                             if (pname != kBUFFER_MAP_POINTER) return void(raise(n, kINVALID_ENUM));
                             auto it = n->mapped.find(target);
                             if (out) *out = it == n->mapped.end() ? nullptr : it->second.pointer;
                           },
                           names};
  t.glGetBufferPointervARB = t.glGetBufferPointerv;
}

}  // namespace tessera::pack
