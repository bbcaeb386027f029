// Decoders of the program queries whose sizes the registry cannot state (overlay.toml,
// "Program queries"): the client says how many values it expects; GL on the server may write
// more (a peer can ask for fewer than there are), so GL writes into storage of its own size
// and only the values asked for travel back.

#include <algorithm>
#include <cstring>
#include <vector>

#include "joined_strings.h"
#include "tessera/unpacker/unpacker.h"

namespace tessera::unpacker {
namespace {

constexpr GLenum kUNIFORM_BLOCK_ACTIVE_UNIFORMS = 0x8A42,
                 kUNIFORM_BLOCK_ACTIVE_UNIFORM_INDICES = 0x8A43;
constexpr GLsizei kMaxCount = 1 << 20;

// The reply of a query: its values, or none when GL raised an error (GL then writes nothing,
// and neither does the client).
template <class T>
bool reply_with(ReplySink& reply, std::uint64_t request_id, bool failed, Output<T>& out) {
  ReplyWriter w(reply, request_id);
  if (failed)
    w.no_output();
  else
    w.output(out);
  w.send();
  return true;
}

bool d_get_active_uniform_blockiv(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t request_id = 0;
  GLuint program, index;
  GLenum pname;
  GLsizei count;
  if (!r.get(request_id) || !r.get(program) || !r.get(index) || !r.get(pname) || !r.get(count))
    return false;
  if (count < 0 || count > kMaxCount) return r.fail("value count " + std::to_string(count));
  Output<GLint> out(r, codec::byte_count(codec::elems(count), 4), "params");
  if (!out.ok()) return false;
  if (out.refused()) return reply_with(reply, request_id, true, out);
  std::size_t have = 1;
  if (pname == kUNIFORM_BLOCK_ACTIVE_UNIFORM_INDICES) {
    GLint n = 0;
    t.glGetActiveUniformBlockiv(program, index, kUNIFORM_BLOCK_ACTIVE_UNIFORMS, &n);
    have = std::size_t(std::clamp<GLint>(n, 0, kMaxCount));
  }
  std::vector<GLint> values(std::max<std::size_t>(have, 1) + 4, 0);
  ErrorWatch watch(r, t);
  t.glGetActiveUniformBlockiv(program, index, pname, values.data());
  bool failed = watch.failed();
  std::copy_n(values.begin(), std::min(values.size(), std::size_t(count)), out.data());
  return reply_with(reply, request_id, failed, out);
}

bool d_get_uniform_indices(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t request_id = 0;
  GLuint program;
  GLsizei count, bytes;
  if (!r.get(request_id) || !r.get(program) || !r.get(count) || !r.get(bytes)) return false;
  const GLchar* joined = nullptr;
  if (!r.array(joined, codec::elems(bytes), "joined")) return false;
  std::vector<const GLchar*> names;
  if (!split_strings(r, joined, bytes, count, &names)) return false;
  Output<GLuint> out(r, codec::byte_count(codec::elems(count), 4), "indices");
  if (!out.ok()) return false;
  if (out.refused()) return reply_with(reply, request_id, true, out);
  ErrorWatch watch(r, t);
  t.glGetUniformIndices(program, count, names.data(), out.data());
  bool failed = watch.failed();
  return reply_with(reply, request_id, failed, out);
}

bool d_transform_feedback_varyings(Reader& r, const DispatchTable& t, ReplySink&) {
  GLuint program;
  GLsizei count, bytes;
  GLenum mode;
  // Scalars first, then arrays (docs/wire-format.md).
  if (!r.get(program) || !r.get(count) || !r.get(bytes) || !r.get(mode)) return false;
  const GLchar* joined = nullptr;
  if (!r.array(joined, codec::elems(bytes), "joined")) return false;
  std::vector<const GLchar*> names;
  if (!split_strings(r, joined, bytes, count, &names)) return false;
  t.glTransformFeedbackVaryings(program, count, names.data(), mode);
  return true;
}

// An evaluator map's values: at most GL_MAX_EVAL_ORDER (30 in Mesa, 1024 allowed here)
// squared control points of 4 values.
bool d_get_map_values(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t request_id = 0;
  GLenum target, query, type;
  GLsizei count;
  if (!r.get(request_id) || !r.get(target) || !r.get(query) || !r.get(type) || !r.get(count))
    return false;
  if (count < 0 || count > kMaxCount) return r.fail("value count " + std::to_string(count));
  if (type != 0x1404 && type != 0x1406 && type != 0x140A)
    return r.fail("map value type " + std::to_string(type));
  Output<GLuint> out(r, codec::typed_values_bytes(count, type), "data");
  if (!out.ok()) return false;
  if (out.refused()) return reply_with(reply, request_id, true, out);
  ErrorWatch watch(r, t);
  GLint order[2] = {0, 0};
  t.glGetMapiv(target, 0x0A01 /* GL_ORDER */, order);
  std::size_t points =
      std::size_t(std::clamp(order[0], 1, 1024)) * std::size_t(std::clamp(order[1], 1, 1024));
  std::vector<double> values(std::max<std::size_t>(points * 4, 4) + 4, 0.0);
  std::size_t elem = type == 0x140A ? 8 : 4;
  if (type == 0x140A) t.glGetMapdv(target, query, values.data());
  if (type == 0x1406) t.glGetMapfv(target, query, reinterpret_cast<GLfloat*>(values.data()));
  if (type == 0x1404) t.glGetMapiv(target, query, reinterpret_cast<GLint*>(values.data()));
  bool failed = watch.failed();
  std::memcpy(out.data(), values.data(), std::min(values.size() * 8, std::size_t(count) * elem));
  return reply_with(reply, request_id, failed, out);
}

// Pixel maps: GL writes the map's whole size (GL_PIXEL_MAP_*_SIZE), whatever the peer asked.
GLenum pixel_map_size_pname(GLenum map) {
  return map >= 0x0C70 && map <= 0x0C79 ? map + (0x0CB0 - 0x0C70) : 0;
}

bool pixel_map_type_ok(Reader& r, GLenum type) {
  if (type == 0x1406 || type == 0x1405 || type == 0x1403) return true;
  return r.fail("pixel map value type " + std::to_string(type));
}

void get_pixel_map(const DispatchTable& t, GLenum map, GLenum type, void* into) {
  if (type == 0x1406) t.glGetPixelMapfv(map, static_cast<GLfloat*>(into));
  if (type == 0x1405) t.glGetPixelMapuiv(map, static_cast<GLuint*>(into));
  if (type == 0x1403) t.glGetPixelMapusv(map, static_cast<GLushort*>(into));
}

bool d_get_pixel_map_values(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t request_id = 0;
  GLenum map, type;
  GLsizei count;
  if (!r.get(request_id) || !r.get(map) || !r.get(type) || !r.get(count)) return false;
  if (count < 0 || count > kMaxCount) return r.fail("value count " + std::to_string(count));
  if (!pixel_map_type_ok(r, type)) return false;
  Output<GLuint> out(r, codec::pixel_map_words(count, type) * 4, "data");
  if (!out.ok()) return false;
  if (out.refused()) return reply_with(reply, request_id, true, out);
  ErrorWatch watch(r, t);
  GLint size = 0;
  if (GLenum pname = pixel_map_size_pname(map)) t.glGetIntegerv(pname, &size);
  std::vector<GLuint> values(std::size_t(std::clamp<GLint>(size, 1, kMaxCount)) + 1, 0);
  // GL would write into a bound pack buffer: the values are wanted here.
  GLint pack = 0;
  t.glGetIntegerv(0x88ED /* GL_PIXEL_PACK_BUFFER_BINDING */, &pack);
  if (pack) t.glBindBuffer(0x88EB /* GL_PIXEL_PACK_BUFFER */, 0);
  get_pixel_map(t, map, type, values.data());
  if (pack) t.glBindBuffer(0x88EB, GLuint(pack));
  bool failed = watch.failed();
  std::size_t bytes = std::size_t(count) * (type == 0x1403 ? 2 : 4);
  std::memcpy(out.data(), values.data(), std::min(bytes, values.size() * 4));
  return reply_with(reply, request_id, failed, out);
}

bool buffer_bound(const DispatchTable& t, GLenum binding) {
  GLint b = 0;
  t.glGetIntegerv(binding, &b);
  return b != 0;
}

// Offsets into pixel buffers: only with one bound (as the other offset commands).
bool d_get_pixel_map_offset(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum map, type;
  GLintptr offset;
  if (!r.get(map) || !r.get(type) || !r.get(offset)) return false;
  if (!pixel_map_type_ok(r, type)) return false;
  if (offset < 0) return r.gl_error(0x0501, "negative buffer offset " + std::to_string(offset));
  if (!buffer_bound(t, 0x88ED))
    return r.gl_error(0x0502, "an offset was sent but no pixel pack buffer is bound");
  get_pixel_map(t, map, type, reinterpret_cast<void*>(offset));
  return true;
}

bool d_pixel_map_offset(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum map, type;
  GLsizei size;
  GLintptr offset;
  if (!r.get(map) || !r.get(type) || !r.get(size) || !r.get(offset)) return false;
  if (!pixel_map_type_ok(r, type)) return false;
  if (offset < 0) return r.gl_error(0x0501, "negative buffer offset " + std::to_string(offset));
  if (!buffer_bound(t, 0x88EF /* GL_PIXEL_UNPACK_BUFFER_BINDING */))
    return r.gl_error(0x0502, "an offset was sent but no pixel unpack buffer is bound");
  const void* p = reinterpret_cast<const void*>(offset);
  if (type == 0x1406) t.glPixelMapfv(map, size, static_cast<const GLfloat*>(p));
  if (type == 0x1405) t.glPixelMapuiv(map, size, static_cast<const GLuint*>(p));
  if (type == 0x1403) t.glPixelMapusv(map, size, static_cast<const GLushort*>(p));
  return true;
}

}  // namespace

void register_program_decoders(Unpacker& u) {
  u.set_decoder(slot::crGetPixelMapValues, &d_get_pixel_map_values);
  u.set_decoder(slot::crGetPixelMapOffset, &d_get_pixel_map_offset);
  u.set_decoder(slot::crPixelMapOffset, &d_pixel_map_offset);
  // The generic forms could not say how many values GL writes: never GL's call with a
  // pointer of the decoder's.
  u.set_decoder(slot::glGetPixelMapfv, nullptr);
  u.set_decoder(slot::glGetPixelMapuiv, nullptr);
  u.set_decoder(slot::glGetPixelMapusv, nullptr);
  u.set_decoder(slot::crGetActiveUniformBlockiv, &d_get_active_uniform_blockiv);
  u.set_decoder(slot::crGetUniformIndices, &d_get_uniform_indices);
  u.set_decoder(slot::crTransformFeedbackVaryings, &d_transform_feedback_varyings);
  u.set_decoder(slot::crGetMapValues, &d_get_map_values);
}

}  // namespace tessera::unpacker
