#include "sync_objects.h"

#include <algorithm>
#include <cstring>

namespace tessera::pack {
namespace {

constexpr GLenum kINVALID_ENUM = 0x0500, kINVALID_VALUE = 0x0501;
constexpr GLenum kSYNC_GPU_COMMANDS_COMPLETE = 0x9117, kOBJECT_TYPE = 0x9112,
                 kSYNC_CONDITION = 0x9113, kSYNC_STATUS = 0x9114, kSYNC_FLAGS = 0x9115,
                 kSYNC_FENCE = 0x9116, kUNSIGNALED = 0x9118, kSIGNALED = 0x9119,
                 kALREADY_SIGNALED = 0x911A, kCONDITION_SATISFIED = 0x911C, kWAIT_FAILED = 0x911D;
constexpr GLbitfield kSYNC_FLUSH_COMMANDS_BIT = 0x1;
constexpr GLuint64 kTIMEOUT_IGNORED = ~GLuint64{0};

}  // namespace

void SyncSlots::install(DispatchTable& t, SyncObjects* objects, const DispatchTable* out,
                        Refuser* errors) {
  objects_ = objects;
  caller_ = {out, errors};
  t.glFenceSync = {[](void* s, GLenum condition, GLbitfield flags) -> GLsync {
                     auto* k = static_cast<SyncSlots*>(s);
                     return k->objects_->fence(k->caller_, condition, flags);
                   },
                   this};
  t.glClientWaitSync = {[](void* s, GLsync sync, GLbitfield flags, GLuint64 timeout) -> GLenum {
                          auto* k = static_cast<SyncSlots*>(s);
                          return k->objects_->client_wait(k->caller_, sync, flags, timeout);
                        },
                        this};
  t.glWaitSync = {[](void* s, GLsync sync, GLbitfield flags, GLuint64 timeout) {
                    auto* k = static_cast<SyncSlots*>(s);
                    k->objects_->wait(k->caller_, sync, flags, timeout);
                  },
                  this};
  t.glDeleteSync = {[](void* s, GLsync sync) {
                      auto* k = static_cast<SyncSlots*>(s);
                      k->objects_->remove(k->caller_, sync);
                    },
                    this};
  t.glObjectPtrLabel = {[](void* s, const void* ptr, GLsizei length, const GLchar* label) {
                          auto* k = static_cast<SyncSlots*>(s);
                          k->objects_->set_label(k->caller_, ptr, length, label);
                        },
                        this};
  t.glGetObjectPtrLabel = {
      [](void* s, const void* ptr, GLsizei size, GLsizei* length, GLchar* label) {
        auto* k = static_cast<SyncSlots*>(s);
        k->objects_->get_label(k->caller_, ptr, size, length, label);
      },
      this};
  t.glObjectPtrLabelKHR = t.glObjectPtrLabel;
  t.glGetObjectPtrLabelKHR = t.glGetObjectPtrLabel;
  t.glIsSync = {[](void* s, GLsync sync) -> GLboolean {
                  return static_cast<SyncSlots*>(s)->objects_->is(sync);
                },
                this};
  t.glGetSynciv = {
      [](void* s, GLsync sync, GLenum pname, GLsizei count, GLsizei* length, GLint* values) {
        auto* k = static_cast<SyncSlots*>(s);
        k->objects_->get(k->caller_, sync, pname, count, length, values);
      },
      this};
}

GLsync SyncObjects::fence(const Caller& c, GLenum condition, GLbitfield flags) {
  if (condition != kSYNC_GPU_COMMANDS_COMPLETE) return c.errors->raise(kINVALID_ENUM), nullptr;
  if (flags != 0) return c.errors->raise(kINVALID_VALUE), nullptr;
  std::lock_guard lock(mutex_);
  // Handles the program never dereferences: distinct, never null, never reused.
  std::uintptr_t h = next_++ << 4;
  fences_[h] = false;
  return reinterpret_cast<GLsync>(h);
}

void SyncObjects::finish_locked(const Caller& c) {
  c.out->glFinish();
  for (auto& [handle, signalled] : fences_) signalled = true;
}

GLenum SyncObjects::client_wait(const Caller& c, GLsync s, GLbitfield flags, GLuint64 timeout) {
  std::lock_guard lock(mutex_);
  if (!live_locked(s)) return c.errors->raise(kINVALID_VALUE), kWAIT_FAILED;
  if (flags & ~kSYNC_FLUSH_COMMANDS_BIT) return c.errors->raise(kINVALID_VALUE), kWAIT_FAILED;
  if (fences_[key(s)]) return kALREADY_SIGNALED;
  finish_locked(c);
  // A poll (timeout 0) finds the fence signalled, as it is once the round trip is back.
  return timeout == 0 ? kALREADY_SIGNALED : kCONDITION_SATISFIED;
}

void SyncObjects::wait(const Caller& c, GLsync s, GLbitfield flags, GLuint64 timeout) {
  std::lock_guard lock(mutex_);
  if (!live_locked(s) || flags != 0 || timeout != kTIMEOUT_IGNORED) c.errors->raise(kINVALID_VALUE);
}

void SyncObjects::remove(const Caller& c, GLsync s) {
  if (!s) return;  // GL ignores the null sync
  std::lock_guard lock(mutex_);
  if (!fences_.erase(key(s))) c.errors->raise(kINVALID_VALUE);
  labels_.erase(key(s));
}

// Mesa's GL_MAX_LABEL_LENGTH: a label of this many characters or more is GL_INVALID_VALUE.
constexpr GLsizei kMaxLabelLength = 256;

void SyncObjects::set_label(const Caller& c, const void* ptr, GLsizei length, const GLchar* label) {
  GLsync s = static_cast<GLsync>(const_cast<void*>(ptr));
  std::lock_guard lock(mutex_);
  if (!live_locked(s)) return c.errors->raise(kINVALID_VALUE);
  if (!label) {
    labels_.erase(key(s));
    return;
  }
  std::size_t n = length < 0 ? std::strlen(label) : std::size_t(length);
  if (n >= std::size_t(kMaxLabelLength)) return c.errors->raise(kINVALID_VALUE);
  if (n == 0)
    labels_.erase(key(s));
  else
    labels_[key(s)].assign(label, n);
}

void SyncObjects::get_label(const Caller& c, const void* ptr, GLsizei size, GLsizei* length,
                            GLchar* label) {
  GLsync s = static_cast<GLsync>(const_cast<void*>(ptr));
  std::lock_guard lock(mutex_);
  if (!live_locked(s) || size < 0) return c.errors->raise(kINVALID_VALUE);
  auto it = labels_.find(key(s));
  const std::string none;
  const std::string& text = it == labels_.end() ? none : it->second;
  // Without a buffer the length of the whole label; with one, what fits and its NUL.
  if (!label) {
    if (length) *length = GLsizei(text.size());
    return;
  }
  if (size == 0) {
    if (length) *length = 0;
    return;
  }
  std::size_t n = std::min(text.size(), std::size_t(size) - 1);
  std::memcpy(label, text.data(), n);
  label[n] = '\0';
  if (length) *length = GLsizei(n);
}

GLboolean SyncObjects::is(GLsync s) {
  std::lock_guard lock(mutex_);
  return live_locked(s) ? 1 : 0;
}

void SyncObjects::get(const Caller& c, GLsync s, GLenum pname, GLsizei count, GLsizei* length,
                      GLint* values) {
  std::lock_guard lock(mutex_);
  if (!live_locked(s)) return c.errors->raise(kINVALID_VALUE);
  if (count < 0) return c.errors->raise(kINVALID_VALUE);
  GLint v = 0;
  switch (pname) {
    case kOBJECT_TYPE:
      v = GLint(kSYNC_FENCE);
      break;
    case kSYNC_CONDITION:
      v = GLint(kSYNC_GPU_COMMANDS_COMPLETE);
      break;
    case kSYNC_FLAGS:
      v = 0;
      break;
    case kSYNC_STATUS:
      // A program that polls the status waits for it to change: the round trip tells.
      if (!fences_[key(s)]) finish_locked(c);
      v = GLint(fences_[key(s)] ? kSIGNALED : kUNSIGNALED);
      break;
    default:
      return c.errors->raise(kINVALID_ENUM);
  }
  if (count > 0 && values) values[0] = v;
  if (length) *length = count > 0 ? 1 : 0;
}

}  // namespace tessera::pack
