#pragma once

// Multisample windows of the egl backend.
//
// EGL exports no multisample renderbuffer as an image (Mesa refuses one), so a window's shared
// images stay single-sampled and hold its resolved picture, and every context that binds a
// multisample window draws into multisample renderbuffers of its own, attached to the FBO
// that stands in for framebuffer 0. Samples and images meet by blits, done in that context:
// - resolve (samples to images) wherever the picture may be looked at from outside the
//   context: before a swap shows it, when the context lets go of the window, and before a
//   command reads framebuffer 0 (GL refuses reads of a multisample FBO, where a multisample
//   window resolves, so those reads are made from the images);
// - load (images to every sample) when the context binds the window and another context has
//   changed the images since, and for the front buffer after a swap.
// So contexts taking turns at one multisample window see each other's pixels, resolved: what
// one drew keeps its samples only in the context that drew it.

#include <atomic>
#include <cstdint>
#include <memory>

#include "egl_gl.h"

namespace tessera::render::egl {

// A window's content version: every resolve into its images, and every swap that changes its
// front, counts up. Shared by the window and its views (a view outlives a destroyed window
// until its context next binds something).
using ContentVersion = std::shared_ptr<std::atomic<std::uint64_t>>;

struct MultisampleView {
  static constexpr std::uint64_t kStale = ~std::uint64_t{0};
  // The context's multisample renderbuffers (front: double-buffered windows; depth: a
  // DEPTH24_STENCIL8 one when the window has depth or stencil), and two FBOs only these
  // blits bind: one of the samples, one of the view's imported images.
  GLuint color = 0, front = 0, depth = 0, samples_fbo = 0, images_fbo = 0;
  int width = 0, height = 0;
  std::uint64_t content = kStale;  // the version the samples hold
  ContentVersion window;
};

// The imported images of a view, as `attach` needs them.
struct ViewImages {
  GLuint color = 0, front = 0, depth_texture = 0;  // front, depth_texture: 0 when none
};

// The renderbuffer names are the caller's: front and depth are 0 when the window has no front
// or depth/stencil image. Gives the view's samples storage for a `width` x `height` window and
// attaches it: the samples to `view_fbo` (depth and stencil as the window has them) and to
// samples_fbo, the images to images_fbo. The caller has the context current and puts its bindings
// back afterwards; false when an FBO is not complete (the sample count too high, out of memory).
bool attach(const OwnGL& gl, MultisampleView& v, const ViewImages& images, GLuint view_fbo,
            int samples, int width, int height, bool depth, bool stencil);

// Blits between samples and images with the context's framebuffer bindings and scissor test
// put back afterwards. `front_only`: only the front colour buffer is loaded (after a swap).
void resolve_samples(const OwnGL& gl, MultisampleView& v);
void load_samples(const OwnGL& gl, MultisampleView& v, bool front_only = false);

}  // namespace tessera::render::egl
