#pragma once

// Feedback and selection (GL 1.0, sections 5.3 and 5.4). The program hands GL a buffer that
// GL fills while it draws in GL_FEEDBACK or GL_SELECT mode; its contents are defined once the
// program leaves that mode with glRenderMode. The buffer is the program's memory, so it stays
// here: the server gets a buffer of its own of the same size (crFeedbackBuffer,
// crSelectBuffer), and when glRenderMode leaves a mode that wrote one, what was written is
// read back (crGetRenderModeData) into the program's buffer. Per context, as in GL.

#include <functional>
#include <map>

#include "tessera/dispatch/command_info.h"

namespace tessera::pack {

class RenderModeClient {
 public:
  // Feedback holds window coordinates: a wall server draws its tile with the viewport moved
  // by the tile's origin, so what it wrote is moved back by the caller before the program
  // sees it (tilesort; pack leaves it alone).
  using FixFeedback = std::function<void(GLenum type, GLfloat* values, GLsizei count)>;

  // `out` is where the commands and the read-backs go (the SPU's own table, or the one of
  // the server that answers queries); `context` tells the context current on this thread.
  void install(DispatchTable& table, const DispatchTable* out, std::function<GLuint()> context,
               FixFeedback fix = nullptr);

  // The program's render mode as this client followed it (GL_RENDER until told otherwise).
  GLenum mode() const;

 private:
  struct State {
    GLenum mode = 0x1C00;  // GL_RENDER
    GLsizei feedback_size = 0;
    GLenum feedback_type = 0;
    GLfloat* feedback = nullptr;
    GLsizei select_size = 0;
    GLuint* select = nullptr;
  };
  State& state() { return by_context_[context_()]; }
  GLint render_mode(GLenum mode);

  const DispatchTable* out_ = nullptr;
  DispatchTable next_{};
  std::function<GLuint()> context_;
  FixFeedback fix_;
  std::map<GLuint, State> by_context_;
  int outside_render_ = 0;  // contexts whose mode is GL_FEEDBACK or GL_SELECT
};

}  // namespace tessera::pack
