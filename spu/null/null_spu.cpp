// null: swallows every call. Queries get answers a program can live with (zeros, fresh object
// names, "complete" framebuffers, a GLX 1.4 with fake contexts), so a program runs into it
// unchanged; benchmarks use it to measure the cost of the layers in front of it.

#include <X11/Xutil.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "local_glx.h"
#include "tessera/dispatch/get_counts.h"
#include "tessera/spu/spu.h"

namespace tessera {
namespace {

constexpr GLenum kGL_VENDOR = 0x1F00, kGL_RENDERER = 0x1F01, kGL_VERSION = 0x1F02,
                 kGL_EXTENSIONS = 0x1F03, kGL_SHADING_LANGUAGE_VERSION = 0x8B8C;
constexpr GLenum kGL_FRAMEBUFFER_COMPLETE = 0x8CD5;

class NullSpu : public Spu {
 public:
  NullSpu() {
    fill_zero(table);
    DispatchTable& t = table;
    t.glGetString = {&get_string, this};
    t.glGetError = {[](void*) -> GLenum { return 0; }, this};
    t.glGetIntegerv = {&get_values<GLint>, this};
    t.glGetFloatv = {&get_values<GLfloat>, this};
    t.glGetDoublev = {&get_values<GLdouble>, this};
    t.glGetBooleanv = {&get_values<GLboolean>, this};
    t.glGetInteger64v = {&get_values<GLint64>, this};
    t.glGenTextures = {&gen_names, this};
    t.glGenBuffers = {&gen_names, this};
    t.glGenFramebuffers = {&gen_names, this};
    t.glGenRenderbuffers = {&gen_names, this};
    t.glGenVertexArrays = {&gen_names, this};
    t.glGenQueries = {&gen_names, this};
    t.glGenLists = {
        [](void* s, GLsizei n) -> GLuint { return self(s)->next_name_.fetch_add(n > 0 ? n : 0); },
        this};
    t.glCreateShader = {[](void* s, GLenum) -> GLuint { return self(s)->next_name_++; }, this};
    t.glCreateProgram = {[](void* s) -> GLuint { return self(s)->next_name_++; }, this};
    t.glCheckFramebufferStatus = {[](void*, GLenum) -> GLenum { return kGL_FRAMEBUFFER_COMPLETE; },
                                  this};

    glx::install_identity(t);
    t.glXChooseVisual = {[](void*, Display* d, int screen, int*) -> XVisualInfo* {
                           return glx::default_visual(d, screen);
                         },
                         this};
    t.glXGetVisualFromFBConfig = {[](void*, Display* d, GLXFBConfig) -> XVisualInfo* {
                                    return glx::default_visual(d, d ? DefaultScreen(d) : 0);
                                  },
                                  this};
    t.glXChooseFBConfig = {&fbconfigs, this};
    t.glXGetFBConfigs = {[](void* s, Display* d, int screen, int* n) -> GLXFBConfig* {
                           return fbconfigs(s, d, screen, nullptr, n);
                         },
                         this};
    t.glXGetFBConfigAttrib = {[](void*, Display*, GLXFBConfig, int, int* v) -> int {
                                if (v) *v = 1;
                                return 0;
                              },
                              this};
    t.glXCreateContext = {[](void* s, Display*, XVisualInfo*, GLXContext, Bool) -> GLXContext {
                            return self(s)->new_context();
                          },
                          this};
    t.glXCreateNewContext = {[](void* s, Display*, GLXFBConfig, int, GLXContext,
                                Bool) -> GLXContext { return self(s)->new_context(); },
                             this};
    t.glXCreateContextAttribsARB = {[](void* s, Display*, GLXFBConfig, GLXContext, Bool,
                                       const int*) -> GLXContext { return self(s)->new_context(); },
                                    this};
    t.glXMakeCurrent = {[](void* s, Display* d, GLXDrawable w, GLXContext c) -> Bool {
                          return self(s)->make_current(d, w, w, c);
                        },
                        this};
    t.glXMakeContextCurrent = {
        [](void* s, Display* d, GLXDrawable w, GLXDrawable r, GLXContext c) -> Bool {
          return self(s)->make_current(d, w, r, c);
        },
        this};
    t.glXGetCurrentContext = {[](void* s) -> GLXContext { return self(s)->current().ctx; }, this};
    t.glXGetCurrentDrawable = {[](void* s) -> GLXDrawable { return self(s)->current().draw; },
                               this};
    t.glXGetCurrentReadDrawable = {[](void* s) -> GLXDrawable { return self(s)->current().read; },
                                   this};
    t.glXGetCurrentDisplay = {[](void* s) -> Display* { return self(s)->current().dpy; }, this};
  }

 private:
  struct Current {
    Display* dpy = nullptr;
    GLXDrawable draw = 0, read = 0;
    GLXContext ctx = nullptr;
  };

  static NullSpu* self(void* s) { return static_cast<NullSpu*>(s); }

  GLXContext new_context() {
    // Distinct, never-dereferenced handles: the faker only compares them.
    return reinterpret_cast<GLXContext>(static_cast<std::uintptr_t>(0x7e550000 + next_ctx_++));
  }
  Bool make_current(Display* d, GLXDrawable w, GLXDrawable r, GLXContext c) {
    std::lock_guard lock(mu_);
    current_[std::this_thread::get_id()] = {d, w, r, c};
    return True;
  }
  Current current() {
    std::lock_guard lock(mu_);
    auto it = current_.find(std::this_thread::get_id());
    return it == current_.end() ? Current{} : it->second;
  }

  static const GLubyte* get_string(void*, GLenum name) {
    const char* s = "";
    switch (name) {
      case kGL_VENDOR:
        s = "Tessera";
        break;
      case kGL_RENDERER:
        s = "Tessera null SPU";
        break;
      case kGL_VERSION:
        s = "2.1 Tessera null";
        break;
      case kGL_SHADING_LANGUAGE_VERSION:
        s = "1.20";
        break;
      case kGL_EXTENSIONS:
        s = "";
        break;
    }
    return reinterpret_cast<const GLubyte*>(s);
  }
  template <class T>
  static void get_values(void*, GLenum pname, T* out) {
    if (!out) return;
    for (int i = 0; i < get_value_count(pname); ++i) out[i] = T{};
  }
  static void gen_names(void* s, GLsizei n, GLuint* names) {
    for (GLsizei i = 0; names && i < n; ++i) names[i] = self(s)->next_name_++;
  }
  static GLXFBConfig* fbconfigs(void*, Display*, int, const int*, int* n) {
    // One config; the program frees the array with XFree, which is free().
    auto* list = static_cast<GLXFBConfig*>(std::malloc(sizeof(GLXFBConfig)));
    if (!list) return nullptr;
    list[0] = reinterpret_cast<GLXFBConfig>(static_cast<std::uintptr_t>(0x7e5f0001));
    if (n) *n = 1;
    return list;
  }

  std::atomic<GLuint> next_name_{1};
  std::atomic<unsigned> next_ctx_{1};
  std::mutex mu_;
  std::unordered_map<std::thread::id, Current> current_;
};

std::unique_ptr<Spu> create(const SpuArgs&, std::string*) {
  return std::make_unique<NullSpu>();
}

const SpuDescriptor kDescriptor{
    kSpuAbi, kDispatchAbi, "null", "swallows every call; answers queries with harmless values",
    true,    nullptr,      0,      &create};

}  // namespace
}  // namespace tessera

TESSERA_SPU_EXPORT(tessera::kDescriptor)
