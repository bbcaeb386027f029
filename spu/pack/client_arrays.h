#pragma once

// Client-side vertex arrays for the pack SPU. Array pointers name the program's memory, which
// the server cannot see, so a draw that uses client arrays is sent as what GL 2.1 defines it
// to be (section 2.8): one ArrayElement per index between Begin and End, each a run of
// immediate-mode attribute calls. The server then renders exactly what the arrays say.
// Arrays in buffer objects, whose data is on the server already, go as offsets
// (crArrayPointerOffset, crVertexAttribPointerOffset) and their draws as they are. A draw that
// mixes the two kinds (or reads client arrays through indices in a buffer object) sends the
// used range of its client arrays as scratch buffer objects and draws from buffers only.

#include <array>
#include <map>
#include <vector>

#include "tessera/dispatch/command_info.h"
#include "tessera/dispatch/tables.h"
#include "tessera/packer/packer.h"

namespace tessera::pack {

class ClientArrays {
 public:
  // Overrides the array slots of `table`; `out` is the table ArrayElement expands into (the
  // pack SPU's own, so the expanded calls are encoded like any other).
  void install(DispatchTable& table, const DispatchTable* out, packer::Packer* pk);
  // The table expansions and uploads go through from now on (a copy of the SPU's table
  // without the layers that must see only the program's calls: BeginEndGuard).
  void output_to(const DispatchTable* out) { out_ = out; }
  // Draws from client arrays go to the server as buffer objects of the used range, drawn by
  // GL's own array path (pack: exactly what Mesa does, current values included), instead of
  // their Begin/End expansion (tilesort, which routes the expanded vertices by their bounds).
  void upload_client_draws(bool on) { upload_draws_ = on; }
  // Where the GL errors found here go: a draw from client arrays with a negative count,
  // first or draw count is GL's GL_INVALID_VALUE, and draws nothing.
  void report_errors_to(Refuser* errors) { errors_ = errors; }

 private:
  struct Array {
    bool enabled = false;
    GLint size = 4;
    GLenum type = 0x1406;  // GL_FLOAT
    GLsizei stride = 0;
    const void* pointer = nullptr;
    GLuint buffer = 0;  // GL_ARRAY_BUFFER when the pointer was set: nonzero = server data
    bool normalized = false;
    // Generic attributes only: set by glVertexAttribIPointer (integers reach the shader as
    // integers) or glVertexAttribLPointer (doubles as doubles).
    enum class Kind { kFloat, kInteger, kDouble } kind = Kind::kFloat;
    GLuint divisor = 0;  // glVertexAttribDivisor: one element per `divisor` instances
  };
  static constexpr int kTextureUnits = 8;
  static constexpr int kAttribs = 16;

  Array* array_for(GLenum cap);
  // What the enabled arrays are: in client memory, in buffer objects, or both (refused).
  enum class Source { kNone, kClient, kBuffers, kMixed };
  Source source() const;
  bool refuse_mixed(const char* what);
  // Sends the enabled client arrays' elements lo..hi as scratch buffer objects and points the
  // server's arrays at them, so that a draw mixing them with buffer objects can run there.
  // Attributes with a divisor send the elements `in`'s instances read instead.
  struct Instancing;
  void upload_client_arrays(GLuint lo, GLuint hi, const Instancing* in = nullptr);
  // The smallest and largest index of a draw (fetched from the server when in a buffer).
  bool index_range(GLsizei count, GLenum type, const void* indices, GLuint* lo, GLuint* hi);
  void element(GLint i);
  void draw(GLenum mode, GLint first, GLsizei count);
  void draw_indexed(GLenum mode, GLsizei count, GLenum type, const void* indices);
  // The instanced and base-vertex draws (client_arrays_instanced.cpp): client arrays always
  // go as scratch buffers, since no Begin/End expansion has instances. `forward` makes the
  // program's own call when the arrays are all on the server already.
  struct Instancing {
    GLsizei instances = 1;
    GLint basevertex = 0;
    GLuint baseinstance = 0;
  };
  template <class F>
  void draw_instanced(GLint first, GLsizei count, Instancing in, F&& forward);
  void draw_indexed_instanced(GLenum mode, GLsizei count, GLenum type, const void* indices,
                              Instancing in);
  // Uploads the client arrays a draw of vertices lo..hi (before basevertex) and `in`'s
  // instances reads.
  void upload_for(GLuint lo, GLuint hi, Instancing in);
  void install_instanced(DispatchTable& t);
  // The array state glGet* and glGetVertexAttrib* name, answered from st_
  // (client_arrays_queries.cpp): false for any other pname.
  bool array_value(GLenum pname, GLint* out) const;
  bool attrib_value(GLuint index, GLenum pname, GLint* out) const;
  void install_queries(DispatchTable& t);
  void set(Array& a, GLint size, GLenum type, GLsizei stride, const void* p);
  void forget_buffers(GLsizei n, const GLuint* names);
  // One generic attribute's element as the immediate-mode call GL 2.1 defines for it.
  void attribute(GLuint index, const Array& a, GLint i) const;
  // Points the server's generic attribute `index` at `offset` in its bound array buffer.
  void attrib_offset(GLuint index, const Array& a, GLintptr offset);
  // Vertex array objects own the arrays and the element buffer binding (not the array
  // buffer binding or the client active texture): binding one swaps them in.
  void bind_vertex_array(GLuint vao);
  void interleaved(GLenum format, GLsizei stride, const void* pointer);
  void delete_vertex_arrays(GLsizei n, const GLuint* names);

  // The vertex-array state GL_CLIENT_VERTEX_ARRAY_BIT names, kept whole so that the client
  // attribute stack saves and restores it as one (and glClientAttribDefaultEXT resets it).
  struct State {
    Array vertex, normal, color, fog, edge, index;
    Array secondary = [] {
      Array a;
      a.size = 3;  // GL's default GL_SECONDARY_COLOR_ARRAY_SIZE
      return a;
    }();
    std::array<Array, kTextureUnits> tex{};
    std::array<Array, kAttribs> attrib{};
    GLuint client_active = 0;
    GLuint array_buffer = 0, element_buffer = 0;
    GLuint vertex_array = 0;  // the bound vertex array object, 0 the default one
  };
  void push(GLbitfield mask);
  void pop();
  void defaults(GLbitfield mask);
  struct Saved {
    bool arrays;  // the push had GL_CLIENT_VERTEX_ARRAY_BIT
    State state;
  };
  std::vector<Saved> stack_;

  const DispatchTable* out_ = nullptr;
  packer::Packer* pk_ = nullptr;
  DispatchTable next_{};  // the slots as they were: draws without client arrays go there
  State st_;              // the arrays as the program set them
  std::map<GLuint, State> vertex_arrays_;  // the arrays of the objects not bound now
  bool reported_ = false;
  Refuser* errors_ = nullptr;
  // GL_INVALID_VALUE for a negative count (true: the draw is GL's error and is dropped).
  bool negative(std::int64_t v) const {
    if (v >= 0) return false;
    if (errors_) errors_->raise(0x0501);
    return true;
  }
  bool upload_draws_ = false;
  bool in_begin_ = false;  // between the program's glBegin and glEnd
  // A draw from client arrays that the expansion cannot express: GL's array path draws it
  // (no vertex nor generic attribute 0 array, whose calls would emit the vertices), or pack.
  bool upload_instead() const;
};

}  // namespace tessera::pack
