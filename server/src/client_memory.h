#pragma once

// The cap on what one client's objects take on the server. Texture images, buffer stores and
// renderbuffers are the server's memory that a few bytes of stream can ask for (a
// glTexImage3D or glBufferData with no data allocates whatever size it names), so one
// client could take the server, and every other client's tiles, down with them. Each
// allocating call is charged to the client before it reaches GL; one that would take the
// client past its cap is not made, and the program's glGetError reports GL_OUT_OF_MEMORY,
// as GL does when it has no memory. Nothing else of the client or the server is touched.
//
// What is counted: the storage a call asks for (width x height x depth x bytes per texel of
// its internal format, times its samples; a compressed image's size; a buffer's size),
// against the object it lands in (the one bound, or named by a DSA call) and its level and
// face, so that re-specifying an image replaces its charge. Deleting objects, and destroying
// the last context of a share group, give the charges back. A call GL then refuses keeps its
// charge until the object is respecified or deleted (an overcount, never an undercount).
// Not counted: what a display list compiled (GL_COMPILE) holds, shaders and programs, GL's
// own bookkeeping.

#include <compare>
#include <cstdint>
#include <map>
#include <string>
#include <type_traits>

#include "tessera/dispatch_table.h"
#include "tessera/unpacker/unpacker.h"

namespace tessera::server {

class ClientMemory {
 public:
  // `errors`: where the client's GL_OUT_OF_MEMORY waits for its glGetError; `client`: its
  // name in the server's log.
  ClientMemory(std::uint64_t cap, const DispatchTable& head, unpacker::StreamErrors* errors,
               std::string client);
  ClientMemory(const ClientMemory&) = delete;
  ClientMemory& operator=(const ClientMemory&) = delete;

  // Wraps `t`'s allocating and deleting calls (which otherwise go to `head`).
  void install(DispatchTable& t);

  // What the session table sees of contexts (the client's ids).
  void context_created(GLuint ctx, GLuint share);
  void context_destroyed(GLuint ctx);
  void made_current(GLuint ctx) { current_ = ctx; }
  // Between glBegin and glEnd GL allocates nothing (and a query there is an error); in a
  // list compiled with GL_COMPILE nothing runs.
  void set_passing(bool passing) { passing_ = passing; }

  std::uint64_t used() const { return used_; }
  std::uint64_t cap() const { return cap_; }

  // Bytes a texel of `internalformat` takes (an estimate from above for the formats Mesa
  // stores padded; 4 for those it does not list).
  static std::uint64_t texel_bytes(GLenum internalformat);

 private:
  enum class Kind : std::uint8_t { kTexture, kBuffer, kRenderbuffer };
  struct Key {
    GLuint group;
    Kind kind;
    GLuint name;
    std::uint32_t part;  // a texture's level * 8 + cube face; 0 for the others
    auto operator<=>(const Key&) const = default;
  };
  static constexpr std::uint32_t kWholeStorage = 0xFFFFFFF0u;  // glTexStorage: every level
  static constexpr std::uint32_t kMipmaps = 0xFFFFFFF1u;       // glGenerateMipmap's levels

  template <class S, auto M, class Rule>
  struct Thunk;
  template <auto M, class Rule>
  void hook(DispatchTable& t);

  // The rules: true lets the call through (charged, or not an allocation to count).
  bool tex_image(GLenum target, GLint level, GLenum internalformat, GLsizei w, GLsizei h, GLsizei d,
                 GLsizei samples, const char* call);
  bool compressed_image(GLenum target, GLint level, GLsizei bytes, const char* call);
  bool tex_storage(GLenum target, GLuint texture, GLsizei levels, GLenum internalformat, GLsizei w,
                   GLsizei h, GLsizei d, GLsizei samples, const char* call);
  bool generate_mipmap(GLenum target, GLuint texture);
  bool buffer_store(GLenum target, GLuint buffer, GLsizeiptr size, const char* call);
  bool renderbuffer_store(GLuint renderbuffer, bool bound, GLenum internalformat, GLsizei w,
                          GLsizei h, GLsizei samples, const char* call);
  void release(Kind kind, GLsizei n, const GLuint* names);

  // The current context's share group, or 0 when the call has no context to land in (or
  // GL would refuse it anyway).
  GLuint group() const;
  // The name bound to `binding`, or -1 when the query is GL's error (an enum the context
  // lacks: the call itself is then GL's error too). The program's own pending error is kept.
  long bound(GLenum binding);
  // Moves an error GL holds (the program's) to where the program's glGetError finds it, so
  // that the queries made here do not take it.
  void keep_program_error();
  void raise(GLenum error);
  // Charges `bytes` to `key`, or to the whole of an object (its parts replaced) when
  // `whole`; false (the error raised and logged) when that passes the cap.
  bool charge(const Key& key, std::uint64_t bytes, bool whole, const char* call);
  // What `key` (or, when `whole`, its whole object) holds now.
  std::uint64_t held(const Key& key, bool whole) const;
  bool over_cap(const Key& key, std::uint64_t bytes, bool whole) const;
  // The key of an image call's level and face of the bound texture; false when there is
  // nothing to count (no context, a proxy or unknown target, a level GL refuses).
  bool image_key(GLenum target, GLint level, Key* key);
  // Whether extents pass GL's own limits for `target` (then GL refuses the call itself).
  bool beyond_limits(GLenum target, GLsizei w, GLsizei h, GLsizei d);
  std::uint64_t object_bytes(GLuint group, Kind kind, GLuint name, bool level0_only) const;
  void erase_object(GLuint group, Kind kind, GLuint name);

  std::uint64_t cap_;
  const DispatchTable& head_;
  unpacker::StreamErrors* errors_;
  std::string client_;
  std::map<Key, std::uint64_t> held_;
  std::uint64_t used_ = 0;
  std::map<GLuint, GLuint> group_of_;  // context -> the first context of its share group
  GLuint current_ = 0;
  bool passing_ = false;
  std::uint64_t refusals_ = 0;
};

}  // namespace tessera::server
