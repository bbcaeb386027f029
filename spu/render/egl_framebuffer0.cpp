#include "egl_framebuffer0.h"

#include <vector>

namespace tessera::render::egl {

struct Framebuffer0::Translations {
  struct Current {
    Framebuffer0* b;
    ContextViews* c;
    explicit Current(void* self) : b(static_cast<Framebuffer0*>(self)), c(b->current_(b->owner_)) {}
    GLint binding(GLenum target) const {
      GLint v = 0;
      b->gl_.GetIntegerv(
          target == kREAD_FRAMEBUFFER ? kREAD_FRAMEBUFFER_BINDING : kDRAW_FRAMEBUFFER_BINDING, &v);
      return v;
    }
    // The window view bound to `target`, or nullptr when a program FBO (or nothing of ours)
    // is bound.
    View* bound(GLenum target) const { return c ? c->view_of(binding(target)) : nullptr; }
    // What a DSA command's framebuffer `fb` is: 0 becomes the window's FBO.
    GLuint named(GLuint fb, bool read = false) const {
      if (fb != 0 || !c) return fb;
      return read ? c->read_fbo : c->draw_fbo;
    }
  };

  template <auto Member>
  static void bind_framebuffer(void* self, GLenum target, GLuint fb) {
    Current cur(self);
    auto& next = cur.b->next_.*Member;
    if (fb == 0 && cur.c) {
      if (target == kFRAMEBUFFER) {
        next(kDRAW_FRAMEBUFFER, cur.c->draw_fbo);
        next(kREAD_FRAMEBUFFER, cur.c->read_fbo);
        return;
      }
      fb = target == kREAD_FRAMEBUFFER ? cur.c->read_fbo : cur.c->draw_fbo;
    }
    next(target, fb);
  }
  template <auto Member>
  static void delete_framebuffers(void* self, GLsizei n, const GLuint* names) {
    Current cur(self);
    (cur.b->next_.*Member)(n, names);
    // Deleting the bound FBO binds 0, which must be the window again.
    if (!cur.c) return;
    if (cur.binding(kDRAW_FRAMEBUFFER) == 0)
      cur.b->gl_.BindFramebuffer(kDRAW_FRAMEBUFFER, cur.c->draw_fbo);
    if (cur.binding(kREAD_FRAMEBUFFER) == 0)
      cur.b->gl_.BindFramebuffer(kREAD_FRAMEBUFFER, cur.c->read_fbo);
  }
  // Both colour buffers of a double-buffered window's FBO, for GL_FRONT_AND_BACK and GL_LEFT.
  static bool draws_both(const View& v, GLenum buf) {
    return v.has_front && (buf == kFRONT_AND_BACK || buf == kLEFT);
  }
  static constexpr GLenum kBoth[] = {kCOLOR_ATTACHMENT0, kCOLOR_ATTACHMENT1};
  static void draw_buffer(void* self, GLenum buf) {
    Current cur(self);
    if (View* v = cur.bound(kDRAW_FRAMEBUFFER)) {
      v->draw_buffer = buf;
      if (draws_both(*v, buf)) return cur.b->next_.glDrawBuffers(2, kBoth);
      buf = color_buffer(buf, v->has_front);
    }
    cur.b->next_.glDrawBuffer(buf);
  }
  static void read_buffer(void* self, GLenum buf) {
    Current cur(self);
    if (View* v = cur.bound(kREAD_FRAMEBUFFER)) {
      v->read_buffer = buf;
      buf = read_color_buffer(buf, v->has_front);
    }
    cur.b->next_.glReadBuffer(buf);
  }
  template <auto Member>
  static void draw_buffers(void* self, GLsizei n, const GLenum* bufs) {
    Current cur(self);
    View* v = cur.bound(kDRAW_FRAMEBUFFER);
    if (!v || !bufs || n < 1 || n > kMaxDrawBuffers) return (cur.b->next_.*Member)(n, bufs);
    GLenum mapped[kMaxDrawBuffers];
    for (GLsizei i = 0; i < n; ++i) mapped[i] = color_buffer(bufs[i], v->has_front);
    v->draw_buffer = bufs[0];
    (cur.b->next_.*Member)(n, mapped);
  }
  static void named_draw_buffer(void* self, GLuint fb, GLenum buf) {
    Current cur(self);
    GLuint f = cur.named(fb);
    if (View* v = fb == 0 && cur.c ? cur.c->view_of(static_cast<GLint>(f)) : nullptr) {
      v->draw_buffer = buf;
      if (draws_both(*v, buf)) return cur.b->next_.glNamedFramebufferDrawBuffers(f, 2, kBoth);
      buf = color_buffer(buf, v->has_front);
    }
    cur.b->next_.glNamedFramebufferDrawBuffer(f, buf);
  }
  static void named_draw_buffers(void* self, GLuint fb, GLsizei n, const GLenum* bufs) {
    Current cur(self);
    GLuint f = cur.named(fb);
    View* v = fb == 0 && cur.c ? cur.c->view_of(static_cast<GLint>(f)) : nullptr;
    if (!v || !bufs || n < 1 || n > kMaxDrawBuffers)
      return cur.b->next_.glNamedFramebufferDrawBuffers(f, n, bufs);
    GLenum mapped[kMaxDrawBuffers];
    for (GLsizei i = 0; i < n; ++i) mapped[i] = color_buffer(bufs[i], v->has_front);
    v->draw_buffer = bufs[0];
    cur.b->next_.glNamedFramebufferDrawBuffers(f, n, mapped);
  }
  static void named_read_buffer(void* self, GLuint fb, GLenum buf) {
    Current cur(self);
    GLuint f = cur.named(fb, true);
    if (View* v = fb == 0 && cur.c ? cur.c->view_of(static_cast<GLint>(f)) : nullptr) {
      v->read_buffer = buf;
      buf = read_color_buffer(buf, v->has_front);
    }
    cur.b->next_.glNamedFramebufferReadBuffer(f, buf);
  }

  template <class T, auto Member>
  static void get(void* self, GLenum pname, T* out) {
    auto* b = static_cast<Framebuffer0*>(self);
    (b->next_.*Member)(pname, out);
    switch (pname) {
      case kDRAW_FRAMEBUFFER_BINDING:
      case kREAD_FRAMEBUFFER_BINDING:
      case kDRAW_BUFFER:
      case kDRAW_BUFFER0:
      case kREAD_BUFFER:
        break;
      default:
        return;  // the common case costs one compare
    }
    Current cur(self);
    if (!out || !cur.c) return;
    GLint answer = 0;
    if (pname == kDRAW_FRAMEBUFFER_BINDING || pname == kREAD_FRAMEBUFFER_BINDING) {
      b->gl_.GetIntegerv(pname, &answer);
      if (!cur.c->view_of(answer)) return;
      answer = 0;
    } else {
      GLenum target = pname == kREAD_BUFFER ? kREAD_FRAMEBUFFER : kDRAW_FRAMEBUFFER;
      View* v = cur.bound(target);
      if (!v) return;
      answer = static_cast<GLint>(target == kREAD_FRAMEBUFFER ? v->read_buffer : v->draw_buffer);
    }
    *out = static_cast<T>(answer);
  }

  // The answer for the default framebuffer's parts, from the FBO's attachments.
  static void fix_attachment_answer(GLenum pname, GLint* params) {
    if (!params) return;
    if (pname == kFRAMEBUFFER_ATTACHMENT_OBJECT_TYPE && *params != static_cast<GLint>(kNONE))
      *params = static_cast<GLint>(kFRAMEBUFFER_DEFAULT);
    if (pname == kFRAMEBUFFER_ATTACHMENT_OBJECT_NAME) *params = 0;
  }
  template <auto Member>
  static void get_attachment(void* self, GLenum target, GLenum a, GLenum pname, GLint* params) {
    Current cur(self);
    View* v = cur.bound(target);
    bool window = v != nullptr;
    (cur.b->next_.*Member)(target, window ? attachment(a, v->has_front) : a, pname, params);
    if (window) fix_attachment_answer(pname, params);
  }
  static void get_named_attachment(void* self, GLuint fb, GLenum a, GLenum pname, GLint* params) {
    Current cur(self);
    bool window = fb == 0 && cur.c;
    View* v = window ? cur.c->view_of(static_cast<GLint>(cur.named(fb))) : nullptr;
    cur.b->next_.glGetNamedFramebufferAttachmentParameteriv(
        cur.named(fb), window ? attachment(a, v && v->has_front) : a, pname, params);
    if (window) fix_attachment_answer(pname, params);
  }
  // glClearBuffer of draw buffer 0 while GL_FRONT_AND_BACK or GL_LEFT is selected clears both
  // colour attachments (an FBO's draw buffer 0 is one); the default framebuffer's other draw
  // buffers are GL_NONE then, which clear nothing.
  template <class T, auto Member>
  static void clear_buffer(void* self, GLenum buffer, GLint drawbuffer, const T* value) {
    Current cur(self);
    View* v = buffer == kCOLOR ? cur.bound(kDRAW_FRAMEBUFFER) : nullptr;
    if (!v || !draws_both(*v, v->draw_buffer))
      return (cur.b->next_.*Member)(buffer, drawbuffer, value);
    if (drawbuffer != 0) return;
    (cur.b->next_.*Member)(buffer, 0, value);
    (cur.b->next_.*Member)(buffer, 1, value);
  }

  // Commands that read framebuffer 0 read a multisample window's images, resolved first: GL
  // refuses to read a multisample FBO, where it resolves a multisample window.
  template <auto Member, class S>
  struct FromImages;
  template <auto Member, class R, class... A>
  struct FromImages<Member, Slot<R, A...>> {
    static R call(void* self, A... a) {
      Current cur(self);
      View* v = cur.bound(kREAD_FRAMEBUFFER);
      if (!v || !v->samples) return (cur.b->next_.*Member)(a...);
      const OwnGL& gl = cur.b->gl_;
      resolve_samples(gl, v->ms);
      gl.BindFramebuffer(kREAD_FRAMEBUFFER, v->ms.images_fbo);
      gl.ReadBuffer(read_color_buffer(v->read_buffer, v->has_front));
      struct Rebind {
        const OwnGL& gl;
        GLuint fbo;
        ~Rebind() { gl.BindFramebuffer(kREAD_FRAMEBUFFER, fbo); }
      } rebind{gl, v->fbo};
      return (cur.b->next_.*Member)(a...);
    }
  };

  // Attachment lists of glInvalidate*: GL_COLOR/GL_DEPTH/GL_STENCIL become the FBO's.
  static bool map_attachments(GLsizei n, const GLenum* in, std::vector<GLenum>* out,
                              bool front = false) {
    if (!in || n < 1 || n > 64) return false;
    out->assign(in, in + n);
    for (GLenum& a : *out) a = attachment(a, front);
    return true;
  }
  static void invalidate(void* self, GLenum target, GLsizei n, const GLenum* atts) {
    Current cur(self);
    std::vector<GLenum> mapped;
    View* v = cur.bound(target);
    if (v && map_attachments(n, atts, &mapped, v->has_front))
      return cur.b->next_.glInvalidateFramebuffer(target, n, mapped.data());
    cur.b->next_.glInvalidateFramebuffer(target, n, atts);
  }
  static void invalidate_sub(void* self, GLenum target, GLsizei n, const GLenum* atts, GLint x,
                             GLint y, GLsizei w, GLsizei h) {
    Current cur(self);
    std::vector<GLenum> mapped;
    View* v = cur.bound(target);
    if (v && map_attachments(n, atts, &mapped, v->has_front))
      return cur.b->next_.glInvalidateSubFramebuffer(target, n, mapped.data(), x, y, w, h);
    cur.b->next_.glInvalidateSubFramebuffer(target, n, atts, x, y, w, h);
  }
  static void invalidate_named(void* self, GLuint fb, GLsizei n, const GLenum* atts) {
    Current cur(self);
    std::vector<GLenum> mapped;
    if (fb == 0 && cur.c && map_attachments(n, atts, &mapped))
      return cur.b->next_.glInvalidateNamedFramebufferData(cur.named(fb), n, mapped.data());
    cur.b->next_.glInvalidateNamedFramebufferData(fb, n, atts);
  }
  static void invalidate_named_sub(void* self, GLuint fb, GLsizei n, const GLenum* atts, GLint x,
                                   GLint y, GLsizei w, GLsizei h) {
    Current cur(self);
    std::vector<GLenum> mapped;
    if (fb == 0 && cur.c && map_attachments(n, atts, &mapped))
      return cur.b->next_.glInvalidateNamedFramebufferSubData(cur.named(fb), n, mapped.data(), x, y,
                                                              w, h);
    cur.b->next_.glInvalidateNamedFramebufferSubData(fb, n, atts, x, y, w, h);
  }

  static void install(Framebuffer0& f, DispatchTable& t) {
    f.next_ = t;
    t.glBindFramebuffer = {&bind_framebuffer<&DispatchTable::glBindFramebuffer>, &f};
    t.glBindFramebufferEXT = {&bind_framebuffer<&DispatchTable::glBindFramebufferEXT>, &f};
    t.glDeleteFramebuffers = {&delete_framebuffers<&DispatchTable::glDeleteFramebuffers>, &f};
    t.glDeleteFramebuffersEXT = {&delete_framebuffers<&DispatchTable::glDeleteFramebuffersEXT>, &f};
    t.glDrawBuffer = {&draw_buffer, &f};
    t.glReadBuffer = {&read_buffer, &f};
    t.glDrawBuffers = {&draw_buffers<&DispatchTable::glDrawBuffers>, &f};
    t.glDrawBuffersARB = {&draw_buffers<&DispatchTable::glDrawBuffersARB>, &f};
    t.glDrawBuffersATI = {&draw_buffers<&DispatchTable::glDrawBuffersATI>, &f};
    t.glNamedFramebufferDrawBuffer = {&named_draw_buffer, &f};
    t.glNamedFramebufferDrawBuffers = {&named_draw_buffers, &f};
    t.glNamedFramebufferReadBuffer = {&named_read_buffer, &f};
    t.glGetBooleanv = {&get<GLboolean, &DispatchTable::glGetBooleanv>, &f};
    t.glGetIntegerv = {&get<GLint, &DispatchTable::glGetIntegerv>, &f};
    t.glGetInteger64v = {&get<GLint64, &DispatchTable::glGetInteger64v>, &f};
    t.glGetFloatv = {&get<GLfloat, &DispatchTable::glGetFloatv>, &f};
    t.glGetDoublev = {&get<GLdouble, &DispatchTable::glGetDoublev>, &f};
    t.glGetFramebufferAttachmentParameteriv = {
        &get_attachment<&DispatchTable::glGetFramebufferAttachmentParameteriv>, &f};
    t.glGetFramebufferAttachmentParameterivEXT = {
        &get_attachment<&DispatchTable::glGetFramebufferAttachmentParameterivEXT>, &f};
    t.glGetNamedFramebufferAttachmentParameteriv = {&get_named_attachment, &f};
#define TESSERA_FROM_IMAGES(name) \
  t.name = {&FromImages<&DispatchTable::name, decltype(t.name)>::call, &f};
    TESSERA_FROM_IMAGES(glReadPixels)
    TESSERA_FROM_IMAGES(glReadnPixels)
    TESSERA_FROM_IMAGES(glReadnPixelsARB)
    TESSERA_FROM_IMAGES(glReadnPixelsEXT)
    TESSERA_FROM_IMAGES(glReadnPixelsKHR)
    TESSERA_FROM_IMAGES(glCopyPixels)
    TESSERA_FROM_IMAGES(glCopyTexImage1D)
    TESSERA_FROM_IMAGES(glCopyTexImage1DEXT)
    TESSERA_FROM_IMAGES(glCopyTexImage2D)
    TESSERA_FROM_IMAGES(glCopyTexImage2DEXT)
    TESSERA_FROM_IMAGES(glCopyTexSubImage1D)
    TESSERA_FROM_IMAGES(glCopyTexSubImage1DEXT)
    TESSERA_FROM_IMAGES(glCopyTexSubImage2D)
    TESSERA_FROM_IMAGES(glCopyTexSubImage2DEXT)
    TESSERA_FROM_IMAGES(glCopyTexSubImage3D)
    TESSERA_FROM_IMAGES(glCopyTexSubImage3DEXT)
    TESSERA_FROM_IMAGES(glCopyTextureSubImage1D)
    TESSERA_FROM_IMAGES(glCopyTextureSubImage2D)
    TESSERA_FROM_IMAGES(glCopyTextureSubImage3D)
    TESSERA_FROM_IMAGES(glCopyTextureImage1DEXT)
    TESSERA_FROM_IMAGES(glCopyTextureImage2DEXT)
    TESSERA_FROM_IMAGES(glCopyTextureSubImage1DEXT)
    TESSERA_FROM_IMAGES(glCopyTextureSubImage2DEXT)
    TESSERA_FROM_IMAGES(glCopyTextureSubImage3DEXT)
    TESSERA_FROM_IMAGES(glCopyMultiTexImage1DEXT)
    TESSERA_FROM_IMAGES(glCopyMultiTexImage2DEXT)
    TESSERA_FROM_IMAGES(glCopyMultiTexSubImage1DEXT)
    TESSERA_FROM_IMAGES(glCopyMultiTexSubImage2DEXT)
    TESSERA_FROM_IMAGES(glCopyMultiTexSubImage3DEXT)
#undef TESSERA_FROM_IMAGES
    t.glClearBufferfv = {&clear_buffer<GLfloat, &DispatchTable::glClearBufferfv>, &f};
    t.glClearBufferiv = {&clear_buffer<GLint, &DispatchTable::glClearBufferiv>, &f};
    t.glClearBufferuiv = {&clear_buffer<GLuint, &DispatchTable::glClearBufferuiv>, &f};
    t.glInvalidateFramebuffer = {&invalidate, &f};
    t.glInvalidateSubFramebuffer = {&invalidate_sub, &f};
    t.glInvalidateNamedFramebufferData = {&invalidate_named, &f};
    t.glInvalidateNamedFramebufferSubData = {&invalidate_named_sub, &f};
    t.glClearNamedFramebufferiv = {[](void* s, GLuint fb, GLenum buffer, GLint db, const GLint* v) {
                                     Current cur(s);
                                     cur.b->next_.glClearNamedFramebufferiv(cur.named(fb), buffer,
                                                                            db, v);
                                   },
                                   &f};
    t.glClearNamedFramebufferuiv = {
        [](void* s, GLuint fb, GLenum buffer, GLint db, const GLuint* v) {
          Current cur(s);
          cur.b->next_.glClearNamedFramebufferuiv(cur.named(fb), buffer, db, v);
        },
        &f};
    t.glClearNamedFramebufferfv = {
        [](void* s, GLuint fb, GLenum buffer, GLint db, const GLfloat* v) {
          Current cur(s);
          cur.b->next_.glClearNamedFramebufferfv(cur.named(fb), buffer, db, v);
        },
        &f};
    t.glClearNamedFramebufferfi = {
        [](void* s, GLuint fb, GLenum buffer, GLint db, GLfloat depth, GLint stencil) {
          Current cur(s);
          cur.b->next_.glClearNamedFramebufferfi(cur.named(fb), buffer, db, depth, stencil);
        },
        &f};
    t.glBlitNamedFramebuffer = {
        [](void* s, GLuint read, GLuint draw, GLint sx0, GLint sy0, GLint sx1, GLint sy1, GLint dx0,
           GLint dy0, GLint dx1, GLint dy1, GLbitfield mask, GLenum filter) {
          Current cur(s);
          cur.b->next_.glBlitNamedFramebuffer(cur.named(read, true), cur.named(draw), sx0, sy0, sx1,
                                              sy1, dx0, dy0, dx1, dy1, mask, filter);
        },
        &f};
    t.glCheckNamedFramebufferStatus = {[](void* s, GLuint fb, GLenum target) -> GLenum {
                                         Current cur(s);
                                         return cur.b->next_.glCheckNamedFramebufferStatus(
                                             cur.named(fb, target == kREAD_FRAMEBUFFER), target);
                                       },
                                       &f};
    t.glGetNamedFramebufferParameteriv = {[](void* s, GLuint fb, GLenum pname, GLint* v) {
                                            Current cur(s);
                                            cur.b->next_.glGetNamedFramebufferParameteriv(
                                                cur.named(fb), pname, v);
                                          },
                                          &f};
  }
};

void Framebuffer0::install(DispatchTable& t) {
  Translations::install(*this, t);
}

}  // namespace tessera::render::egl
