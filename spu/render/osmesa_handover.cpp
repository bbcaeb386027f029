#include "osmesa_handover.h"

#include "render_spu.h"

namespace tessera::render {

namespace {

template <class F>
void lookup(F*& fn, void* (*proc)(void*, const char*), void* self, const char* name) {
  fn = reinterpret_cast<F*>(proc(self, name));
}

// GL_{PACK,UNPACK}_{SWAP_BYTES, LSB_FIRST, ROW_LENGTH, SKIP_ROWS, SKIP_PIXELS, ALIGNMENT}
// are six consecutive enums from GL_PACK_SWAP_BYTES or GL_UNPACK_SWAP_BYTES.
constexpr int kStoreRun = 6;

GLenum image_height(GLenum first) {
  return first == GL_PACK_SWAP_BYTES ? GL_PACK_IMAGE_HEIGHT : GL_UNPACK_IMAGE_HEIGHT;
}
GLenum skip_images(GLenum first) {
  return first == GL_PACK_SWAP_BYTES ? GL_PACK_SKIP_IMAGES : GL_UNPACK_SKIP_IMAGES;
}
GLenum buffer_target(GLenum first) {
  return first == GL_PACK_SWAP_BYTES ? GL_PIXEL_PACK_BUFFER : GL_PIXEL_UNPACK_BUFFER;
}
GLenum buffer_binding(GLenum first) {
  return first == GL_PACK_SWAP_BYTES ? GL_PIXEL_PACK_BUFFER_BINDING
                                     : GL_PIXEL_UNPACK_BUFFER_BINDING;
}

struct DepthFormat {
  GLint internal = 0;
  GLenum format = 0, type = 0, attachment = 0;
  GLbitfield bits = 0;
};

// Formats of OSMesa's own buffers (24-bit depth, 8-bit stencil): blits of depth and stencil
// need the same ones on both sides. A visual with stencil but no depth keeps no saved
// stencil (there is no stencil-only texture format to blit from).
DepthFormat depth_format(unsigned visual) {
  const bool depth = visual & kVisualDepth, stencil = visual & kVisualStencil;
  if (depth && stencil)
    return {GL_DEPTH24_STENCIL8, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8,
            GL_DEPTH_STENCIL_ATTACHMENT, GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT};
  if (depth)
    return {GL_DEPTH_COMPONENT24, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, GL_DEPTH_ATTACHMENT,
            GL_DEPTH_BUFFER_BIT};
  return {};
}

}  // namespace

struct WindowHandover::PixelStore {
  GLint run[kStoreRun] = {};
  GLint image_height = 0, skip_images = 0, buffer = 0;
};

WindowHandover::WindowHandover(void* (*proc)(void*, const char*), void* self) {
  lookup(GetIntegerv, proc, self, "glGetIntegerv");
  lookup(IsEnabled, proc, self, "glIsEnabled");
  lookup(Enable, proc, self, "glEnable");
  lookup(Disable, proc, self, "glDisable");
  lookup(Finish, proc, self, "glFinish");
  lookup(PixelStorei, proc, self, "glPixelStorei");
  lookup(BindBuffer, proc, self, "glBindBuffer");
  lookup(ReadPixels, proc, self, "glReadPixels");
  lookup(BindTexture, proc, self, "glBindTexture");
  lookup(TexImage2D, proc, self, "glTexImage2D");
  lookup(BindFramebuffer, proc, self, "glBindFramebuffer");
  lookup(FramebufferTexture2D, proc, self, "glFramebufferTexture2D");
  lookup(DrawBuffer, proc, self, "glDrawBuffer");
  lookup(ReadBuffer, proc, self, "glReadBuffer");
  lookup(BlitFramebuffer, proc, self, "glBlitFramebuffer");
}

bool WindowHandover::ok() const {
  return GetIntegerv && IsEnabled && Enable && Disable && Finish && PixelStorei && BindBuffer &&
         ReadPixels && BindTexture && TexImage2D && BindFramebuffer && FramebufferTexture2D &&
         DrawBuffer && ReadBuffer && BlitFramebuffer;
}

void WindowHandover::reset_pixel_store(GLenum first, PixelStore& saved) const {
  for (int i = 0; i < kStoreRun; ++i) GetIntegerv(first + static_cast<GLenum>(i), &saved.run[i]);
  GetIntegerv(image_height(first), &saved.image_height);
  GetIntegerv(skip_images(first), &saved.skip_images);
  GetIntegerv(buffer_binding(first), &saved.buffer);
  for (int i = 0; i < kStoreRun; ++i)
    PixelStorei(first + static_cast<GLenum>(i), i == kStoreRun - 1 ? 4 : 0);
  PixelStorei(image_height(first), 0);
  PixelStorei(skip_images(first), 0);
  if (saved.buffer) BindBuffer(buffer_target(first), 0);
}

void WindowHandover::restore_pixel_store(GLenum first, const PixelStore& saved) const {
  for (int i = 0; i < kStoreRun; ++i) PixelStorei(first + static_cast<GLenum>(i), saved.run[i]);
  PixelStorei(image_height(first), saved.image_height);
  PixelStorei(skip_images(first), saved.skip_images);
  if (saved.buffer) BindBuffer(buffer_target(first), static_cast<GLuint>(saved.buffer));
}

void WindowHandover::save(unsigned visual, int width, int height, SavedDepth& out) const {
  GLint draw = 0, read = 0;
  GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
  GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
  // OSMesa copies its colour into the window's pixels only with framebuffer 0 bound for
  // drawing.
  if (draw) BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  Finish();
  const DepthFormat f = depth_format(visual);
  std::lock_guard lock(out.mu);
  if (!f.bits) {
    out.values.clear();
  } else {
    if (read) BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    PixelStore store;
    reset_pixel_store(GL_PACK_SWAP_BYTES, store);
    out.values.resize(std::size_t(width) * std::size_t(height));
    ReadPixels(0, 0, width, height, f.format, f.type, out.values.data());
    restore_pixel_store(GL_PACK_SWAP_BYTES, store);
    if (read) BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
  }
  out.width = width;
  out.height = height;
  if (draw) BindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
}

void WindowHandover::load(LoadObjects& o, unsigned visual, int width, int height,
                          const unsigned char* rgba, SavedDepth& depth) const {
  GLint draw = 0, read = 0, texture = 0, draw_buffer = 0;
  GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
  GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
  GetIntegerv(GL_TEXTURE_BINDING_2D, &texture);
  const bool scissor = IsEnabled(GL_SCISSOR_TEST);
  PixelStore store;
  reset_pixel_store(GL_UNPACK_SWAP_BYTES, store);

  GLbitfield mask = GL_COLOR_BUFFER_BIT;
  BindTexture(GL_TEXTURE_2D, o.color);  // a name never generated makes the object
  TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
  BindFramebuffer(GL_READ_FRAMEBUFFER, o.fbo);
  FramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, o.color, 0);
  const DepthFormat f = depth_format(visual);
  {
    std::lock_guard lock(depth.mu);
    const bool have = f.bits && depth.width == width && depth.height == height &&
                      depth.values.size() == std::size_t(width) * std::size_t(height);
    if (have) {
      BindTexture(GL_TEXTURE_2D, o.depth);
      TexImage2D(GL_TEXTURE_2D, 0, f.internal, width, height, 0, f.format, f.type,
                 depth.values.data());
      mask |= f.bits;
    }
    // Detached when there is nothing of the window's size to load: the FBO stays complete.
    FramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_TEXTURE_2D,
                         have && f.attachment == GL_DEPTH_STENCIL_ATTACHMENT ? o.depth : 0, 0);
    if (f.attachment == GL_DEPTH_ATTACHMENT)
      FramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D,
                           have ? o.depth : 0, 0);
  }
  BindTexture(GL_TEXTURE_2D, static_cast<GLuint>(texture));
  restore_pixel_store(GL_UNPACK_SWAP_BYTES, store);

  if (scissor) Disable(GL_SCISSOR_TEST);
  BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  GetIntegerv(GL_DRAW_BUFFER, &draw_buffer);
  // OSMesa's one buffer, whatever the program selected (GL_NONE would copy nothing).
  DrawBuffer(GL_FRONT_LEFT);
  BlitFramebuffer(0, 0, width, height, 0, 0, width, height, mask, GL_NEAREST);
  DrawBuffer(static_cast<GLenum>(draw_buffer));
  if (scissor) Enable(GL_SCISSOR_TEST);
  BindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
  BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
}

}  // namespace tessera::render
