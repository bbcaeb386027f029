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
#include "tessera/packer/packer.h"

namespace tessera::pack {

class ClientArrays {
 public:
  // Overrides the array slots of `table`; `out` is the table ArrayElement expands into (the
  // pack SPU's own, so the expanded calls are encoded like any other).
  void install(DispatchTable& table, const DispatchTable* out, packer::Packer* pk);

 private:
  struct Array {
    bool enabled = false;
    GLint size = 4;
    GLenum type = 0x1406;  // GL_FLOAT
    GLsizei stride = 0;
    const void* pointer = nullptr;
    GLuint buffer = 0;  // GL_ARRAY_BUFFER when the pointer was set: nonzero = server data
    bool normalized = false;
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
  void upload_client_arrays(GLuint lo, GLuint hi);
  // The smallest and largest index of a draw (fetched from the server when in a buffer).
  bool index_range(GLsizei count, GLenum type, const void* indices, GLuint* lo, GLuint* hi);
  void element(GLint i);
  void draw(GLenum mode, GLint first, GLsizei count);
  void draw_indexed(GLenum mode, GLsizei count, GLenum type, const void* indices);
  void set(Array& a, GLint size, GLenum type, GLsizei stride, const void* p);
  void forget_buffers(GLsizei n, const GLuint* names);

  // The vertex-array state GL_CLIENT_VERTEX_ARRAY_BIT names, kept whole so that the client
  // attribute stack saves and restores it as one (and glClientAttribDefaultEXT resets it).
  struct State {
    Array vertex, normal, color, secondary, fog, edge, index;
    std::array<Array, kTextureUnits> tex{};
    std::array<Array, kAttribs> attrib{};
    GLuint client_active = 0;
    GLuint array_buffer = 0, element_buffer = 0;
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
  bool reported_ = false;
};

}  // namespace tessera::pack
