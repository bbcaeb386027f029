// Decoders of Tessera's own commands that stand in for GL calls whose pointers cannot travel
// (docs/wire-format.md, "Client vertex arrays" and "Buffer offsets"). An offset becomes a
// pointer only when a buffer object is bound on the server: otherwise GL would read the
// server's own memory at an address the peer chose.

#include <algorithm>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "joined_strings.h"
#include "tessera/unpacker/unpacker.h"

namespace tessera::unpacker {

void register_program_decoders(Unpacker& u);
void register_list_decoders(Unpacker& u);

namespace {

constexpr GLenum kARRAY_BUFFER_BINDING = 0x8894, kELEMENT_ARRAY_BUFFER_BINDING = 0x8895;
constexpr GLenum kVERTEX_ARRAY = 0x8074, kNORMAL_ARRAY = 0x8075, kCOLOR_ARRAY = 0x8076,
                 kTEXTURE_COORD_ARRAY = 0x8078, kFOG_COORD_ARRAY = 0x8457,
                 kSECONDARY_COLOR_ARRAY = 0x845E, kINDEX_ARRAY = 0x8077, kEDGE_FLAG_ARRAY = 0x8079;

bool bound(const DispatchTable& t, GLenum binding) {
  GLint b[4] = {0, 0, 0, 0};
  t.glGetIntegerv(binding, b);
  return b[0] != 0;
}

const void* as_pointer(GLintptr offset) {
  return reinterpret_cast<const void*>(offset);
}

constexpr std::uint32_t kINVALID_VALUE = 0x0501, kINVALID_OPERATION = 0x0502;

// Whether an offset may become a pointer. When not, *skip says the command is GL's error
// (logged, seen by glGetError) and must not run; false means the stream is malformed.
bool offset_ok(Reader& r, const DispatchTable& t, GLenum binding, GLintptr offset, bool* skip) {
  *skip = true;
  if (offset < 0)
    return r.gl_error(kINVALID_VALUE, "negative buffer offset " + std::to_string(offset));
  if (!bound(t, binding))
    return r.gl_error(kINVALID_OPERATION,
                      "an offset was sent but no buffer object is bound on the server");
  *skip = false;
  return true;
}

// Every enabled vertex array must come from a buffer object: an array in client memory has
// no meaning on the server, and GL would read the server's memory at whatever address the
// array holds (NULL, or a stale offset after its buffer was deleted). The first array that
// does not, or "" when all do.
std::string array_outside_buffers(const DispatchTable& t, bool core) {
  struct Cap {
    GLenum cap, binding;
    const char* name;
  };
  static const Cap kCaps[] = {
      {kVERTEX_ARRAY, 0x8896, "the vertex array"},
      {kNORMAL_ARRAY, 0x8897, "the normal array"},
      {kCOLOR_ARRAY, 0x8898, "the color array"},
      {0x8077, 0x8899, "the index array"},
      {0x8079, 0x889B, "the edge flag array"},
      {kSECONDARY_COLOR_ARRAY, 0x889C, "the secondary color array"},
      {kFOG_COORD_ARRAY, 0x889D, "the fog coordinate array"},
  };
  auto get = [&](GLenum pname) {
    GLint v[4] = {0, 0, 0, 0};
    t.glGetIntegerv(pname, v);
    return v[0];
  };
  GLint units = 0;
  if (!core) {
    for (const Cap& c : kCaps) {
      if (t.glIsEnabled(c.cap) && get(c.binding) == 0) return c.name;
    }
    units = std::min<GLint>(get(0x8871 /* MAX_TEXTURE_COORDS */), 32);
  }
  GLint active = units > 0 ? get(0x84E1 /* CLIENT_ACTIVE_TEXTURE */) : 0;
  std::string outside;
  for (GLint u = 0; u < units && outside.empty(); ++u) {
    t.glClientActiveTexture(0x84C0 + u);
    if (t.glIsEnabled(0x8078) && get(0x889A) == 0)
      outside = "texture coordinate array " + std::to_string(u);
  }
  if (units > 0) t.glClientActiveTexture(static_cast<GLenum>(active));
  if (!outside.empty()) return outside;
  GLint attribs = std::min<GLint>(get(0x8869 /* MAX_VERTEX_ATTRIBS */), 64);
  for (GLint i = 0; i < attribs; ++i) {
    GLint enabled = 0, buffer = 0;
    t.glGetVertexAttribiv(static_cast<GLuint>(i), 0x8622, &enabled);
    if (!enabled) continue;
    t.glGetVertexAttribiv(static_cast<GLuint>(i), 0x889F, &buffer);
    if (!buffer) return "vertex attribute array " + std::to_string(i);
  }
  return "";
}

// Whether the current context has no fixed-function arrays to ask about (asking is its GL
// error): a core profile, or OpenGL ES. Only GL 3.2 and later have profiles
// (GL_CONTEXT_PROFILE_MASK, an error to ask before); earlier contexts are compatibility ones.
bool is_core_profile(const DispatchTable& t) {
  const auto* version = reinterpret_cast<const char*>(t.glGetString(0x1F02 /* VERSION */));
  if (is_es_version(version)) return true;
  int major = 0, minor = 0;
  if (!version || std::sscanf(version, "%d.%d", &major, &minor) != 2) return false;
  if (major < 3 || (major == 3 && minor < 2)) return false;
  GLint mask = 0;
  t.glGetIntegerv(0x9126 /* CONTEXT_PROFILE_MASK */, &mask);
  return mask & 0x1 /* CONTEXT_CORE_PROFILE_BIT */;
}

bool stream_is_core(Reader& r, const DispatchTable& t) {
  StreamErrors* e = r.stream_errors();
  if (!e) return is_core_profile(t);
  if (e->core_profile < 0) e->core_profile = is_core_profile(t) ? 1 : 0;
  return e->core_profile == 1;
}

// Not a malformed stream: GL would draw from client memory, which is not here. The draw is
// skipped as GL's error, and the program goes on.
bool refuse_draw(Reader& r, const std::string& what) {
  r.gl_error(kINVALID_OPERATION,
             what + " is enabled but not in a buffer object on the server; the draw is skipped");
  return false;
}

bool arrays_from_buffers(Reader& r, const DispatchTable& t) {
  std::string outside = array_outside_buffers(t, stream_is_core(r, t));
  return outside.empty() || refuse_draw(r, outside);
}

// Inside glBegin/glEnd only glArrayElement reads the arrays (GL refuses the other draws there
// before reading any), and GL cannot be asked: the answer is the one found at the glBegin.
bool arrays_safe_in_begin(Reader& r, std::string_view name) {
  const StreamErrors* e = r.stream_errors();
  if (name.find("ArrayElement") == std::string_view::npos || !e->arrays_enabled ||
      e->begin_arrays_ok)
    return true;
  return refuse_draw(r, "an array");
}

// Draws that read vertex arrays: the generated decoder runs only when the arrays are safe.
// The operands are decoded either way, so that a malformed draw is still found malformed.
bool d_guarded_draw(Reader& r, const DispatchTable& t, ReplySink& reply) {
  int slot = find_command(r.name());
  if (slot < 0 || !kGeneratedDecoders[slot]) return false;
  const StreamErrors* e = r.stream_errors();
  bool safe = e && e->in_begin ? arrays_safe_in_begin(r, r.name()) : arrays_from_buffers(r, t);
  if (safe) return kGeneratedDecoders[slot](r, t, reply);
  // The draw is skipped: decode it into a table that does nothing.
  static const DispatchTable kNothing = [] {
    DispatchTable n{};
    RawSlot* slots = raw_slots(n);
    for (std::size_t i = 0; i < kCommandCount; ++i)
      slots[i] = {reinterpret_cast<RawFn>(+[]() {}), nullptr};
    return n;
  }();
  return kGeneratedDecoders[slot](r, kNothing, reply);
}

// glGetError: an error this stream raised on the server without GL comes first.
bool d_get_error(Reader& r, const DispatchTable& t, ReplySink& reply) {
  std::uint64_t request_id = 0;
  if (!r.get(request_id)) return false;
  GLenum result = 0;
  StreamErrors* e = r.stream_errors();
  if (e && !e->pending.empty()) {
    result = e->pending.front();
    e->pending.erase(e->pending.begin());
  } else {
    result = t.glGetError();
  }
  ReplyWriter w(reply, request_id);
  w.result(result);
  w.send();
  return true;
}

bool reads_vertex_arrays(std::string_view n) {
  if (n.find("ArrayElement") != std::string_view::npos) return true;
  if (n.find("Draw") == std::string_view::npos) return false;
  for (const char* not_arrays :
       {"DrawBuffer", "DrawTex", "DrawVkImage", "DrawTexture", "DrawMeshTasks"})
    if (n.find(not_arrays) != std::string_view::npos) return false;
  return true;
}

bool d_vertex_attrib_offset(Reader& r, const DispatchTable& t, ReplySink&) {
  GLuint index;
  GLint size;
  GLenum type;
  GLboolean normalized;
  GLsizei stride;
  GLintptr offset;
  if (!r.get(index) || !r.get(size) || !r.get(type) || !r.get(normalized) || !r.get(stride) ||
      !r.get(offset))
    return false;
  bool skip;
  if (!offset_ok(r, t, kARRAY_BUFFER_BINDING, offset, &skip)) return false;
  if (skip) return true;
  t.glVertexAttribPointer(index, size, type, normalized, stride, as_pointer(offset));
  return true;
}

// glVertexAttribIPointer (integer) and glVertexAttribLPointer (double) into the bound buffer:
// the same operands, and `Pointer` names the slot.
template <auto Pointer>
bool d_vertex_attrib_typed_offset(Reader& r, const DispatchTable& t, ReplySink&) {
  GLuint index;
  GLint size;
  GLenum type;
  GLsizei stride;
  GLintptr offset;
  if (!r.get(index) || !r.get(size) || !r.get(type) || !r.get(stride) || !r.get(offset))
    return false;
  bool skip;
  if (!offset_ok(r, t, kARRAY_BUFFER_BINDING, offset, &skip)) return false;
  if (skip) return true;
  (t.*Pointer)(index, size, type, stride, as_pointer(offset));
  return true;
}

bool d_array_offset(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum array, type;
  GLint size;
  GLsizei stride;
  GLintptr offset;
  if (!r.get(array) || !r.get(size) || !r.get(type) || !r.get(stride) || !r.get(offset))
    return false;
  bool skip;
  if (!offset_ok(r, t, kARRAY_BUFFER_BINDING, offset, &skip)) return false;
  if (skip) return true;
  const void* p = as_pointer(offset);
  switch (array) {
    case kVERTEX_ARRAY:
      t.glVertexPointer(size, type, stride, p);
      return true;
    case kNORMAL_ARRAY:
      t.glNormalPointer(type, stride, p);
      return true;
    case kCOLOR_ARRAY:
      t.glColorPointer(size, type, stride, p);
      return true;
    case kTEXTURE_COORD_ARRAY:
      t.glTexCoordPointer(size, type, stride, p);
      return true;
    case kSECONDARY_COLOR_ARRAY:
      t.glSecondaryColorPointer(size, type, stride, p);
      return true;
    case kFOG_COORD_ARRAY:
      t.glFogCoordPointer(type, stride, p);
      return true;
    case kINDEX_ARRAY:
      t.glIndexPointer(type, stride, p);
      return true;
    case kEDGE_FLAG_ARRAY:
      t.glEdgeFlagPointer(stride, p);
      return true;
  }
  return r.fail("array 0x" + std::to_string(array) + " is not a vertex array");
}

bool d_draw_elements_offset(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum mode, type;
  GLsizei count;
  GLintptr offset;
  if (!r.get(mode) || !r.get(count) || !r.get(type) || !r.get(offset)) return false;
  bool skip;
  if (!offset_ok(r, t, kELEMENT_ARRAY_BUFFER_BINDING, offset, &skip)) return false;
  if (skip || !arrays_from_buffers(r, t)) return true;
  t.glDrawElements(mode, count, type, as_pointer(offset));
  return true;
}

std::uint64_t index_size(GLenum type) {
  switch (type) {
    case 0x1401:  // GL_UNSIGNED_BYTE
      return 1;
    case 0x1403:  // GL_UNSIGNED_SHORT
      return 2;
    case 0x1405:  // GL_UNSIGNED_INT
      return 4;
  }
  return 0;
}

// Indices sent with a draw (count >= 0, a known type): their size must be what count and type
// say (else the stream is malformed: false). *skip says the draw is GL's error or reads
// arrays the server does not have, and must not run.
bool inline_indices_ok(Reader& r, const DispatchTable& t, GLsizei count, GLenum type, GLsizei bytes,
                       const void* indices, bool* skip) {
  *skip = true;
  std::uint64_t need = codec::byte_count(codec::elems(count), index_size(type));
  if (indices && need != codec::elems(bytes))
    return r.fail("indices hold " + std::to_string(bytes) + " bytes, count and type say " +
                  std::to_string(need));
  if (!indices && count > 0)
    return r.gl_error(kINVALID_OPERATION,
                      "no indices (a NULL pointer) and no element buffer bound; the draw is "
                      "skipped");
  // With an element buffer bound, GL would take the pointer for an offset.
  if (bound(t, kELEMENT_ARRAY_BUFFER_BINDING))
    return r.gl_error(kINVALID_OPERATION,
                      "indices were sent but an element buffer is bound on the server; the draw "
                      "is skipped");
  *skip = !arrays_from_buffers(r, t);
  return true;
}

bool d_draw_elements_data(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum mode, type;
  GLsizei count, bytes;
  if (!r.get(mode) || !r.get(count) || !r.get(type) || !r.get(bytes)) return false;
  const void* indices = nullptr;
  if (!r.array(indices, codec::elems(bytes), "indices")) return false;
  // A negative count or a bad type is GL's own error: GL raises it and reads nothing.
  if (count < 0 || !index_size(type)) {
    t.glDrawElements(mode, count, type, nullptr);
    return true;
  }
  bool skip;
  if (!inline_indices_ok(r, t, count, type, bytes, indices, &skip)) return false;
  if (skip) return true;
  t.glDrawElements(mode, count, type, indices);
  return true;
}

// The instanced and base-vertex draws: the least GL call that does what was asked, so that a
// server without GL 4.2 still draws what needs only GL 3.2.
void draw_elements_instanced(const DispatchTable& t, GLenum mode, GLsizei count, GLenum type,
                             const void* indices, GLsizei instances, GLint basevertex,
                             GLuint baseinstance) {
  if (baseinstance)
    return t.glDrawElementsInstancedBaseVertexBaseInstance(mode, count, type, indices, instances,
                                                           basevertex, baseinstance);
  if (basevertex)
    return t.glDrawElementsInstancedBaseVertex(mode, count, type, indices, instances, basevertex);
  t.glDrawElementsInstanced(mode, count, type, indices, instances);
}

bool d_draw_elements_instanced_offset(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum mode, type;
  GLsizei count, instances;
  GLintptr offset;
  GLint basevertex;
  GLuint baseinstance;
  if (!r.get(mode) || !r.get(count) || !r.get(type) || !r.get(offset) || !r.get(instances) ||
      !r.get(basevertex) || !r.get(baseinstance))
    return false;
  bool skip;
  if (!offset_ok(r, t, kELEMENT_ARRAY_BUFFER_BINDING, offset, &skip)) return false;
  if (skip || !arrays_from_buffers(r, t)) return true;
  draw_elements_instanced(t, mode, count, type, as_pointer(offset), instances, basevertex,
                          baseinstance);
  return true;
}

bool d_draw_elements_instanced_data(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum mode, type;
  GLsizei count, instances, bytes;
  GLint basevertex;
  GLuint baseinstance;
  if (!r.get(mode) || !r.get(count) || !r.get(type) || !r.get(instances) || !r.get(basevertex) ||
      !r.get(baseinstance) || !r.get(bytes))
    return false;
  const void* indices = nullptr;
  if (!r.array(indices, codec::elems(bytes), "indices")) return false;
  if (count < 0 || !index_size(type) || instances < 0) {
    draw_elements_instanced(t, mode, count, type, nullptr, instances, basevertex, baseinstance);
    return true;
  }
  bool skip;
  if (!inline_indices_ok(r, t, count, type, bytes, indices, &skip)) return false;
  if (skip) return true;
  draw_elements_instanced(t, mode, count, type, indices, instances, basevertex, baseinstance);
  return true;
}

bool d_shader_source(Reader& r, const DispatchTable& t, ReplySink&) {
  GLuint shader;
  GLsizei count, bytes;
  if (!r.get(shader) || !r.get(count) || !r.get(bytes)) return false;
  const GLchar* joined = nullptr;
  if (!r.array(joined, codec::elems(bytes), "joined")) return false;
  std::vector<const GLchar*> strings;
  if (!split_strings(r, joined, bytes, count, &strings)) return false;
  // No strings is not no array: GL refuses a NULL array (GL_INVALID_VALUE) even for a count
  // of 0, which the program's own non-NULL array is not.
  static const GLchar* const kNone[1] = {""};
  t.glShaderSource(shader, count, strings.empty() ? kNone : strings.data(), nullptr);
  return true;
}

// Commands that may enable a vertex array: from then on the stream's glBegin asks about the
// arrays (StreamErrors::in_begin).
template <std::size_t Slot>
bool d_enabling_arrays(Reader& r, const DispatchTable& t, ReplySink& reply) {
  if (StreamErrors* e = r.stream_errors()) e->arrays_enabled = true;
  return kGeneratedDecoders[Slot](r, t, reply);
}

// glEnable takes the array caps too (Mesa's compatibility profile); it is too common to mark
// the stream for every cap.
bool d_enable(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum cap;
  if (!r.get(cap)) return false;
  bool array = (cap >= kVERTEX_ARRAY && cap <= kEDGE_FLAG_ARRAY) || cap == kFOG_COORD_ARRAY ||
               cap == kSECONDARY_COLOR_ARRAY;
  if (StreamErrors* e = r.stream_errors(); e && array) e->arrays_enabled = true;
  t.glEnable(cap);
  return true;
}

}  // namespace

bool arrays_in_buffers(const DispatchTable& t) {
  return array_outside_buffers(t, false).empty();
}

// The current context changes: whether it is a core profile is asked again at the next draw.
bool d_make_current(Reader& r, const DispatchTable& t, ReplySink& reply) {
  if (StreamErrors* e = r.stream_errors()) e->core_profile = e->es_context = -1;
  return kGeneratedDecoders[slot::crMakeCurrent](r, t, reply);
}

void register_protocol_decoders(Unpacker& u) {
  for (std::size_t i = 0; i < kCommandCount; ++i) {
    if (kGeneratedDecoders[i] && !(kCommands[i].flags & CommandInfo::kWindowSystem) &&
        reads_vertex_arrays(kCommands[i].name))
      u.set_decoder(i, &d_guarded_draw);
  }
  u.set_decoder(slot::crVertexAttribPointerOffset, &d_vertex_attrib_offset);
  u.set_decoder(slot::crVertexAttribIPointerOffset,
                &d_vertex_attrib_typed_offset<&DispatchTable::glVertexAttribIPointer>);
  u.set_decoder(slot::crVertexAttribLPointerOffset,
                &d_vertex_attrib_typed_offset<&DispatchTable::glVertexAttribLPointer>);
  u.set_decoder(slot::glGetError, &d_get_error);
  u.set_decoder(slot::glEnable, &d_enable);
  u.set_decoder(slot::glEnableClientState, &d_enabling_arrays<slot::glEnableClientState>);
  u.set_decoder(slot::glEnableClientStateiEXT, &d_enabling_arrays<slot::glEnableClientStateiEXT>);
  u.set_decoder(slot::glEnableClientStateIndexedEXT,
                &d_enabling_arrays<slot::glEnableClientStateIndexedEXT>);
  u.set_decoder(slot::glEnableVertexAttribArray,
                &d_enabling_arrays<slot::glEnableVertexAttribArray>);
  u.set_decoder(slot::glEnableVertexAttribArrayARB,
                &d_enabling_arrays<slot::glEnableVertexAttribArrayARB>);
  u.set_decoder(slot::glEnableVertexArrayAttrib,
                &d_enabling_arrays<slot::glEnableVertexArrayAttrib>);
  u.set_decoder(slot::glEnableVertexArrayAttribEXT,
                &d_enabling_arrays<slot::glEnableVertexArrayAttribEXT>);
  u.set_decoder(slot::glEnableVertexArrayEXT, &d_enabling_arrays<slot::glEnableVertexArrayEXT>);
  u.set_decoder(slot::glBindVertexArray, &d_enabling_arrays<slot::glBindVertexArray>);
  u.set_decoder(slot::glPopClientAttrib, &d_enabling_arrays<slot::glPopClientAttrib>);
  u.set_decoder(slot::crArrayPointerOffset, &d_array_offset);
  u.set_decoder(slot::crDrawElementsOffset, &d_draw_elements_offset);
  u.set_decoder(slot::crDrawElementsData, &d_draw_elements_data);
  u.set_decoder(slot::crDrawElementsInstancedOffset, &d_draw_elements_instanced_offset);
  u.set_decoder(slot::crDrawElementsInstancedData, &d_draw_elements_instanced_data);
  u.set_decoder(slot::crShaderSource, &d_shader_source);
  u.set_decoder(slot::crMakeCurrent, &d_make_current);
  register_program_decoders(u);
  register_list_decoders(u);
}

}  // namespace tessera::unpacker
