#include "egl_multisample.h"

namespace tessera::render::egl {
namespace {

void storage(const OwnGL& gl, GLuint rb, int samples, GLenum format, int width, int height) {
  gl.BindRenderbuffer(kRENDERBUFFER, rb);
  gl.RenderbufferStorageMultisample(kRENDERBUFFER, samples, format, width, height);
}

void attach_renderbuffers(const OwnGL& gl, const MultisampleView& v, bool depth, bool stencil) {
  gl.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kCOLOR_ATTACHMENT0, kRENDERBUFFER, v.color);
  if (v.front)
    gl.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kCOLOR_ATTACHMENT1, kRENDERBUFFER, v.front);
  if (v.depth && depth)
    gl.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kDEPTH_ATTACHMENT, kRENDERBUFFER, v.depth);
  if (v.depth && stencil)
    gl.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kSTENCIL_ATTACHMENT, kRENDERBUFFER, v.depth);
}

bool complete(const OwnGL& gl) {
  return gl.CheckFramebufferStatus(kDRAW_FRAMEBUFFER) == kFRAMEBUFFER_COMPLETE;
}

// Every colour buffer and the depth/stencil from one FBO to the other, whole. Blits are
// scissored, so the scissor test is off meanwhile; the FBOs' read and draw buffers are the
// backend's own to change.
void copy(const OwnGL& gl, const MultisampleView& v, GLuint from, GLuint to, bool front_only) {
  GLint read = 0, draw = 0;
  gl.GetIntegerv(kREAD_FRAMEBUFFER_BINDING, &read);
  gl.GetIntegerv(kDRAW_FRAMEBUFFER_BINDING, &draw);
  const bool scissor = gl.IsEnabled(kSCISSOR_TEST);
  if (scissor) gl.Disablei(kSCISSOR_TEST, 0);
  gl.BindFramebuffer(kREAD_FRAMEBUFFER, from);
  gl.BindFramebuffer(kDRAW_FRAMEBUFFER, to);
  for (GLenum a : {kCOLOR_ATTACHMENT0, kCOLOR_ATTACHMENT1}) {
    if (a == kCOLOR_ATTACHMENT1 ? !v.front : front_only) continue;
    gl.ReadBuffer(a);
    gl.DrawBuffer(a);
    gl.BlitFramebuffer(0, 0, v.width, v.height, 0, 0, v.width, v.height, kCOLOR_BUFFER_BIT,
                       kNEAREST);
  }
  if (v.depth && !front_only)
    gl.BlitFramebuffer(0, 0, v.width, v.height, 0, 0, v.width, v.height,
                       kDEPTH_BUFFER_BIT | kSTENCIL_BUFFER_BIT, kNEAREST);
  gl.BindFramebuffer(kREAD_FRAMEBUFFER, static_cast<GLuint>(read));
  gl.BindFramebuffer(kDRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
  if (scissor) gl.Enablei(kSCISSOR_TEST, 0);
}

}  // namespace

bool attach(const OwnGL& gl, MultisampleView& v, const ViewImages& images, GLuint view_fbo,
            int samples, int width, int height, bool depth, bool stencil) {
  storage(gl, v.color, samples, kRGBA8, width, height);
  if (v.front) storage(gl, v.front, samples, kRGBA8, width, height);
  if (v.depth) storage(gl, v.depth, samples, kDEPTH24_STENCIL8, width, height);
  v.width = width;
  v.height = height;
  v.content = MultisampleView::kStale;
  gl.BindFramebuffer(kDRAW_FRAMEBUFFER, view_fbo);
  attach_renderbuffers(gl, v, depth, stencil);
  if (!complete(gl)) return false;
  gl.BindFramebuffer(kDRAW_FRAMEBUFFER, v.samples_fbo);
  attach_renderbuffers(gl, v, true, true);
  if (!complete(gl)) return false;
  gl.BindFramebuffer(kDRAW_FRAMEBUFFER, v.images_fbo);
  gl.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kCOLOR_ATTACHMENT0, kRENDERBUFFER, images.color);
  if (images.front)
    gl.FramebufferRenderbuffer(kDRAW_FRAMEBUFFER, kCOLOR_ATTACHMENT1, kRENDERBUFFER, images.front);
  if (images.depth_texture) {
    gl.FramebufferTexture2D(kDRAW_FRAMEBUFFER, kDEPTH_ATTACHMENT, kTEXTURE_2D, images.depth_texture,
                            0);
    gl.FramebufferTexture2D(kDRAW_FRAMEBUFFER, kSTENCIL_ATTACHMENT, kTEXTURE_2D,
                            images.depth_texture, 0);
  }
  return complete(gl);
}

void resolve_samples(const OwnGL& gl, MultisampleView& v) {
  copy(gl, v, v.samples_fbo, v.images_fbo, false);
  v.content = v.window->fetch_add(1) + 1;
}

void load_samples(const OwnGL& gl, MultisampleView& v, bool front_only) {
  copy(gl, v, v.images_fbo, v.samples_fbo, front_only);
  v.content = v.window->load();
}

}  // namespace tessera::render::egl
