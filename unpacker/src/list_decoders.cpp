// Display-list calls that Mesa 22.3 cannot compile: a glCallList or glCallLists of a list
// that does not exist, compiled inside a glBegin/glEnd of the list being compiled, crashes
// its display-list compiler (tests/conformance/README.md, "Server crashes"). Such a call
// would do nothing when the list runs unless the list is defined in between; the server
// leaves it out of the list instead of dying with every client's stream. Only GL_COMPILE is
// guarded: during GL_COMPILE_AND_EXECUTE the glBegin is executing, and asking glIsList there
// is GL's error.

#include <cstring>
#include <vector>

#include "tessera/unpacker/unpacker.h"

namespace tessera::unpacker {

bool arrays_in_buffers(const DispatchTable& t);  // protocol_decoders.cpp

namespace {

constexpr GLenum kCOMPILE = 0x1300, kCOMPILE_AND_EXECUTE = 0x1301, kLIST_BASE = 0x0B32;

bool guarded(const Reader& r) {
  const StreamErrors* e = r.stream_errors();
  return e && e->list_mode == kCOMPILE && e->list_in_begin;
}

void note(Reader& r, GLuint list) {
  StreamErrors* e = r.stream_errors();
  if (e->reported_list_guard) return;
  e->reported_list_guard = true;
  e->messages.push_back("left out of a display list: " + std::string(r.name()) + ": list " +
                        std::to_string(list) +
                        " does not exist; calling it inside a glBegin of a list being compiled "
                        "crashes Mesa's display-list compiler, so the call is left out of the "
                        "list");
}

bool d_new_list(Reader& r, const DispatchTable& t, ReplySink&) {
  GLuint list;
  GLenum mode;
  if (!r.get(list) || !r.get(mode)) return false;
  t.glNewList(list, mode);
  if (StreamErrors* e = r.stream_errors()) {
    e->list_mode = list != 0 && (mode == kCOMPILE || mode == kCOMPILE_AND_EXECUTE) ? mode : 0;
    e->list_in_begin = false;
  }
  return true;
}

bool d_end_list(Reader& r, const DispatchTable& t, ReplySink&) {
  t.glEndList();
  if (StreamErrors* e = r.stream_errors()) {
    e->list_mode = 0;
    e->list_in_begin = false;
  }
  return true;
}

bool d_begin(Reader& r, const DispatchTable& t, ReplySink&) {
  GLenum mode;
  if (!r.get(mode)) return false;
  StreamErrors* e = r.stream_errors();
  bool runs = e && e->list_mode != kCOMPILE && !e->in_begin;
  if (runs && e->arrays_enabled) e->begin_arrays_ok = arrays_in_buffers(t);
  t.glBegin(mode);
  if (e && e->list_mode) e->list_in_begin = true;
  if (runs) e->in_begin = true;
  return true;
}

bool d_end(Reader& r, const DispatchTable& t, ReplySink&) {
  t.glEnd();
  if (StreamErrors* e = r.stream_errors()) {
    e->list_in_begin = false;
    if (e->list_mode != kCOMPILE) e->in_begin = false;
  }
  return true;
}

// A list may hold glEnd (or glBegin): after it runs, whether a primitive goes on is not
// known, and the draw guard asks GL again (an error inside a primitive, but never a draw
// from arrays it did not check).
void forget_primitive(Reader& r) {
  if (StreamErrors* e = r.stream_errors(); e && e->list_mode != kCOMPILE) e->in_begin = false;
}

bool d_call_list(Reader& r, const DispatchTable& t, ReplySink&) {
  GLuint list;
  if (!r.get(list)) return false;
  forget_primitive(r);
  if (guarded(r) && !t.glIsList(list)) {
    note(r, list);
    return true;
  }
  t.glCallList(list);
  return true;
}

bool d_call_lists(Reader& r, const DispatchTable& t, ReplySink&) {
  GLsizei n;
  GLenum type;
  if (!r.get(n) || !r.get(type)) return false;
  const void* lists = nullptr;
  if (!r.array(lists, codec::call_lists_bytes(n, type), "lists")) return false;
  forget_primitive(r);
  if (!guarded(r) || n <= 0 || !lists) {
    t.glCallLists(n, type, lists);
    return true;
  }
  // The names as GL reads them (GL 2.1, 5.4), as offsets from the list base; the base is
  // applied when the list runs, so the offsets that exist now stay offsets.
  std::uint64_t bytes = codec::call_lists_bytes(n, type);
  std::uint64_t size = bytes / std::uint64_t(n);
  const auto* p = static_cast<const unsigned char*>(lists);
  GLint base = 0;
  t.glGetIntegerv(kLIST_BASE, &base);
  std::vector<GLuint> kept;
  for (GLsizei i = 0; i < n; ++i) {
    const unsigned char* q = p + std::size_t(i) * size;
    GLuint v = 0;
    switch (type) {
      case 0x1400:
        v = GLuint(GLint(static_cast<signed char>(q[0])));
        break;  // GL_BYTE
      case 0x1401:
        v = q[0];
        break;
      case 0x1402:
        v = GLuint(GLint(static_cast<short>(q[0] | q[1] << 8)));
        break;  // GL_SHORT
      case 0x1403:
        v = GLuint(q[0] | q[1] << 8);
        break;
      case 0x1404:
      case 0x1405:
      case 0x1406: {
        std::memcpy(&v, q, 4);
        if (type == 0x1406) {
          float f;
          std::memcpy(&f, q, 4);
          v = GLuint(f);
        }
        break;
      }
      case 0x1407:
        v = GLuint(q[0]) << 8 | q[1];
        break;  // GL_2_BYTES
      case 0x1408:
        v = GLuint(q[0]) << 16 | GLuint(q[1]) << 8 | q[2];
        break;
      case 0x1409:
        v = GLuint(q[0]) << 24 | GLuint(q[1]) << 16 | GLuint(q[2]) << 8 | q[3];
        break;
      default:
        t.glCallLists(n, type, lists);  // GL's own GL_INVALID_ENUM
        return true;
    }
    if (t.glIsList(GLuint(base) + v))
      kept.push_back(v);
    else
      note(r, GLuint(base) + v);
  }
  if (!kept.empty()) t.glCallLists(GLsizei(kept.size()), 0x1405, kept.data());
  return true;
}

}  // namespace

void register_list_decoders(Unpacker& u) {
  u.set_decoder(slot::glNewList, &d_new_list);
  u.set_decoder(slot::glEndList, &d_end_list);
  u.set_decoder(slot::glBegin, &d_begin);
  u.set_decoder(slot::glEnd, &d_end);
  u.set_decoder(slot::glCallList, &d_call_list);
  u.set_decoder(slot::glCallLists, &d_call_lists);
}

}  // namespace tessera::unpacker
