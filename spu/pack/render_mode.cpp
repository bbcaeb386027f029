#include "render_mode.h"

#include <algorithm>

namespace tessera::pack {
namespace {

constexpr GLenum kRENDER = 0x1C00, kFEEDBACK = 0x1C01, kSELECT = 0x1C02, kRENDER_MODE = 0x0C40;

RenderModeClient* self(void* s) {
  return static_cast<RenderModeClient*>(s);
}

}  // namespace

GLenum RenderModeClient::mode() const {
  // tilesort asks at every draw: with every context in GL_RENDER (nearly always) there is
  // nothing to look up.
  if (outside_render_ == 0) return kRENDER;
  auto it = by_context_.find(context_());
  return it == by_context_.end() ? kRENDER : it->second.mode;
}

GLint RenderModeClient::render_mode(GLenum mode) {
  State& st = state();
  const GLenum leaving = st.mode;
  const GLint result = next_.glRenderMode(mode);
  // GL refuses a bad mode, or a change inside glBegin/glEnd, and keeps the old one: ask.
  GLint now = GLint(kRENDER);
  out_->glGetIntegerv(kRENDER_MODE, &now);
  if (leaving == kRENDER && GLenum(now) != kRENDER) ++outside_render_;
  if (leaving != kRENDER && GLenum(now) == kRENDER) --outside_render_;
  st.mode = GLenum(now);
  if (result == 0 || leaving == st.mode) return result;
  // A negative result: the buffer overflowed, and GL filled all of it.
  if (leaving == kFEEDBACK && st.feedback && st.feedback_size > 0) {
    GLsizei n = result < 0 ? st.feedback_size : std::min(result, st.feedback_size);
    // 32-bit words on the wire, written into the program's floats as they are.
    out_->crGetRenderModeData(kFEEDBACK, n, reinterpret_cast<GLuint*>(st.feedback));
    if (fix_) fix_(st.feedback_type, st.feedback, n);
  }
  if (leaving == kSELECT && st.select && st.select_size > 0) {
    // The result counts hit records, not words: the whole buffer comes back.
    out_->crGetRenderModeData(kSELECT, st.select_size, st.select);
  }
  return result;
}

void RenderModeClient::install(DispatchTable& t, const DispatchTable* out,
                               std::function<GLuint()> context, FixFeedback fix) {
  out_ = out;
  next_ = t;
  context_ = std::move(context);
  fix_ = std::move(fix);
  t.glFeedbackBuffer = {[](void* s, GLsizei size, GLenum type, GLfloat* buffer) {
                          State& st = self(s)->state();
                          // GL keeps the old buffer when it refuses the call in feedback mode.
                          if (st.mode != kFEEDBACK && size >= 0) {
                            st.feedback_size = size;
                            st.feedback_type = type;
                            st.feedback = buffer;
                          }
                          self(s)->out_->crFeedbackBuffer(size, type);
                        },
                        this};
  t.glSelectBuffer = {[](void* s, GLsizei size, GLuint* buffer) {
                        State& st = self(s)->state();
                        if (st.mode != kSELECT && size >= 0) {
                          st.select_size = size;
                          st.select = buffer;
                        }
                        self(s)->out_->crSelectBuffer(size);
                      },
                      this};
  t.glGetPointerv = {[](void* s, GLenum pname, void** out) {
                       State& st = self(s)->state();
                       if (out && pname == 0x0DF0) return void(*out = st.feedback);
                       if (out && pname == 0x0DF3) return void(*out = st.select);
                       self(s)->next_.glGetPointerv(pname, out);
                     },
                     this};
  t.glRenderMode = {[](void* s, GLenum mode) -> GLint { return self(s)->render_mode(mode); }, this};
}

}  // namespace tessera::pack
