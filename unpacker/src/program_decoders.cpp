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
  ReplyWriter w(reply, request_id);
  if (failed)
    w.no_output();
  else
    w.output(out);
  w.send();
  return true;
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
  ErrorWatch watch(r, t);
  t.glGetUniformIndices(program, count, names.data(), out.data());
  bool failed = watch.failed();
  ReplyWriter w(reply, request_id);
  if (failed)
    w.no_output();
  else
    w.output(out);
  w.send();
  return true;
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
  ReplyWriter w(reply, request_id);
  if (failed)
    w.no_output();
  else
    w.output(out);
  w.send();
  return true;
}

}  // namespace

void register_program_decoders(Unpacker& u) {
  u.set_decoder(slot::crGetActiveUniformBlockiv, &d_get_active_uniform_blockiv);
  u.set_decoder(slot::crGetUniformIndices, &d_get_uniform_indices);
  u.set_decoder(slot::crTransformFeedbackVaryings, &d_transform_feedback_varyings);
  u.set_decoder(slot::crGetMapValues, &d_get_map_values);
}

}  // namespace tessera::unpacker
