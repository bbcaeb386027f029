#pragma once

// What the egl backend's files share: the GL enums they use (they include no GL header; the
// generated types are the ones) and the GL functions the backend calls itself, in its root
// context or a client's, straight from Mesa (never through the translated slots).

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "tessera/dispatch_table.h"

namespace tessera::render::egl {

constexpr GLenum kFRAMEBUFFER = 0x8D40, kDRAW_FRAMEBUFFER = 0x8CA9, kREAD_FRAMEBUFFER = 0x8CA8;
constexpr GLenum kDRAW_FRAMEBUFFER_BINDING = 0x8CA6, kREAD_FRAMEBUFFER_BINDING = 0x8CAA;
constexpr GLenum kRENDERBUFFER = 0x8D41, kRENDERBUFFER_BINDING = 0x8CA7;
constexpr GLenum kTEXTURE_2D = 0x0DE1, kTEXTURE_BINDING_2D = 0x8069;
constexpr GLenum kCOLOR_ATTACHMENT0 = 0x8CE0, kCOLOR_ATTACHMENT1 = 0x8CE1,
                 kDEPTH_ATTACHMENT = 0x8D00, kSTENCIL_ATTACHMENT = 0x8D20;
constexpr GLenum kRGBA8 = 0x8058, kDEPTH24_STENCIL8 = 0x88F0, kDEPTH_STENCIL = 0x84F9,
                 kUNSIGNED_INT_24_8 = 0x84FA, kRGBA = 0x1908, kUNSIGNED_BYTE = 0x1401;
constexpr GLenum kNONE = 0, kFRONT_LEFT = 0x0400, kBACK_LEFT = 0x0402, kFRONT = 0x0404,
                 kBACK = 0x0405, kLEFT = 0x0406, kFRONT_AND_BACK = 0x0408;
constexpr GLenum kDRAW_BUFFER = 0x0C01, kREAD_BUFFER = 0x0C02, kDRAW_BUFFER0 = 0x8825;
constexpr GLenum kCOLOR = 0x1800, kDEPTH = 0x1801, kSTENCIL = 0x1802;
constexpr GLenum kFRAMEBUFFER_ATTACHMENT_OBJECT_TYPE = 0x8CD0,
                 kFRAMEBUFFER_ATTACHMENT_OBJECT_NAME = 0x8CD1, kFRAMEBUFFER_DEFAULT = 0x8218;
constexpr GLenum kTEXTURE_MIN_FILTER = 0x2801, kNEAREST = 0x2600;
constexpr GLenum kFRAMEBUFFER_COMPLETE = 0x8CD5;
constexpr GLenum kCOLOR_BUFFER_BIT = 0x4000, kDEPTH_BUFFER_BIT = 0x0100,
                 kSTENCIL_BUFFER_BIT = 0x0400;
constexpr GLenum kMAX_SAMPLES = 0x8D57, kSCISSOR_TEST = 0x0C11;
constexpr int kMaxDrawBuffers = 16;

// The GL functions the backend calls itself (in the root context or a client's).
struct OwnGL {
  void (*GetIntegerv)(GLenum, GLint*);
  void (*BindFramebuffer)(GLenum, GLuint);
  void (*GenFramebuffers)(GLsizei, GLuint*);
  void (*DeleteFramebuffers)(GLsizei, const GLuint*);
  void (*FramebufferRenderbuffer)(GLenum, GLenum, GLenum, GLuint);
  void (*FramebufferTexture2D)(GLenum, GLenum, GLenum, GLuint, GLint);
  GLenum (*CheckFramebufferStatus)(GLenum);
  void (*BindRenderbuffer)(GLenum, GLuint);
  void (*GenRenderbuffers)(GLsizei, GLuint*);
  void (*DeleteRenderbuffers)(GLsizei, const GLuint*);
  void (*RenderbufferStorage)(GLenum, GLenum, GLsizei, GLsizei);
  void (*RenderbufferStorageMultisample)(GLenum, GLsizei, GLenum, GLsizei, GLsizei);
  void (*BindTexture)(GLenum, GLuint);
  void (*GenTextures)(GLsizei, GLuint*);
  void (*DeleteTextures)(GLsizei, const GLuint*);
  void (*TexParameteri)(GLenum, GLenum, GLint);
  void (*TexImage2D)(GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum, const void*);
  void (*EGLImageTargetRenderbufferStorageOES)(GLenum, GLeglImageOES);
  void (*EGLImageTargetTexture2DOES)(GLenum, GLeglImageOES);
  void (*ReadPixels)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*);
  void (*ReadBuffer)(GLenum);
  void (*DrawBuffer)(GLenum);
  void (*DrawBuffers)(GLsizei, const GLenum*);
  void (*BlitFramebuffer)(GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield,
                          GLenum);
  void (*Viewport)(GLint, GLint, GLsizei, GLsizei);
  void (*Scissor)(GLint, GLint, GLsizei, GLsizei);
  void (*ClearColor)(GLfloat, GLfloat, GLfloat, GLfloat);
  void (*Clear)(GLbitfield);
  void (*Finish)();
  GLboolean (*IsEnabled)(GLenum);
  void (*Enablei)(GLenum, GLuint);
  void (*Disablei)(GLenum, GLuint);
};

}  // namespace tessera::render::egl
