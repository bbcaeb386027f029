#include "session_table.h"

#include <cstdio>

#include "tessera/dispatch/tables.h"
#include "tessera/log.h"

namespace tessera::server {
namespace {

SessionTable* self(void* s) {
  return static_cast<SessionTable*>(s);
}

// Client window ids at and above this are refused, so that one client's ids cannot be taken
// for another's windows by accident of numbering.
constexpr GLuint kMaxClientWindow = 0x40000000u;

}  // namespace

SessionTable::SessionTable(Scheduler& scheduler, Stream& stream, const DispatchTable& head,
                           unpacker::StreamErrors* errors, std::uint64_t memory_cap)
    : scheduler_(scheduler),
      stream_(stream),
      head_(head),
      table_(head),
      memory_(memory_cap, head, errors, stream.name()) {
  install();
  memory_.install(table_);
}

void SessionTable::install() {
  DispatchTable& t = table_;
  t.crWindowCreate = {[](void* s, GLuint id, GLuint visual, GLsizei w, GLsizei h) {
                        self(s)->create_window(id, visual, w, h);
                      },
                      this};
  t.crWindowDestroy = {[](void* s, GLuint id) { self(s)->destroy_window(id); }, this};
  t.crWindowSize = {[](void* s, GLuint id, GLsizei w, GLsizei h) {
                      if (GLuint sid = self(s)->window(id, "crWindowSize"))
                        self(s)->head_.crWindowSize(sid, w, h);
                    },
                    this};
  t.crWindowTile = {[](void* s, GLuint id, GLint tile, GLint x, GLint y, GLsizei w, GLsizei h) {
                      self(s)->window_tile(id, tile, x, y, w, h);
                    },
                    this};
  t.crCreateContext = {
      [](void* s, GLuint id, GLuint share, GLuint visual, GLint major, GLint minor, GLint profile) {
        self(s)->create_context(id, share, visual, major, minor, profile);
      },
      this};
  t.crDestroyContext = {[](void* s, GLuint id) { self(s)->destroy_context(id); }, this};
  t.crMakeCurrent = {[](void* s, GLuint w, GLuint r, GLuint c) { self(s)->make_current(w, r, c); },
                     this};
  t.crSwapBuffers = {[](void* s, GLuint w, GLuint flags) { self(s)->swap(w, flags); }, this};
  // A frame is read from the window the client's id names; one never shown has none.
  t.crReadFrame = {[](void* s, GLuint id, GLsizei w, GLsizei h, GLuint* pixels) -> GLint {
                     auto it = self(s)->windows_.find(id);
                     if (it == self(s)->windows_.end() || !it->second.server) return 0;
                     return self(s)->head_.crReadFrame(it->second.server, w, h, pixels);
                   },
                   this};

  // GL allocates nothing between glBegin and glEnd, or in a list it only compiles, and the
  // memory cap's queries would be errors there.
  t.glBegin = {[](void* s, GLenum mode) {
                 self(s)->in_begin_ = true;
                 self(s)->memory_.set_passing(true);
                 self(s)->head_.glBegin(mode);
               },
               this};
  t.glEnd = {[](void* s) {
               self(s)->in_begin_ = false;
               self(s)->memory_.set_passing(self(s)->compile_only_);
               self(s)->head_.glEnd();
             },
             this};
  t.glNewList = {[](void* s, GLuint list, GLenum mode) {
                   self(s)->in_list_ = true;
                   self(s)->compile_only_ = mode == 0x1300;  // GL_COMPILE
                   self(s)->memory_.set_passing(self(s)->in_begin_ || self(s)->compile_only_);
                   self(s)->head_.glNewList(list, mode);
                 },
                 this};
  t.glEndList = {[](void* s) {
                   self(s)->in_list_ = false;
                   self(s)->compile_only_ = false;
                   self(s)->memory_.set_passing(self(s)->in_begin_);
                   self(s)->head_.glEndList();
                 },
                 this};

  t.glBarrierCreateCR = {[](void* s, GLuint name, GLuint count) {
                           if (!self(s)->refuse_inside("glBarrierCreateCR"))
                             self(s)->scheduler_.barrier_create(self(s)->stream_, name, count);
                         },
                         this};
  t.glBarrierDestroyCR = {[](void* s, GLuint name) {
                            if (!self(s)->refuse_inside("glBarrierDestroyCR"))
                              self(s)->scheduler_.barrier_destroy(self(s)->stream_, name);
                          },
                          this};
  t.glBarrierExecCR = {[](void* s, GLuint name) {
                         if (self(s)->refuse_inside("glBarrierExecCR")) return;
                         if (!self(s)->scheduler_.barrier_exec(self(s)->stream_, name))
                           self(s)->cancel();
                       },
                       this};
  t.glSemaphoreCreateCR = {[](void* s, GLuint name, GLuint value) {
                             if (!self(s)->refuse_inside("glSemaphoreCreateCR"))
                               self(s)->scheduler_.semaphore_create(self(s)->stream_, name, value);
                           },
                           this};
  t.glSemaphoreDestroyCR = {[](void* s, GLuint name) {
                              if (!self(s)->refuse_inside("glSemaphoreDestroyCR"))
                                self(s)->scheduler_.semaphore_destroy(self(s)->stream_, name);
                            },
                            this};
  t.glSemaphorePCR = {[](void* s, GLuint name) {
                        if (self(s)->refuse_inside("glSemaphorePCR")) return;
                        if (!self(s)->scheduler_.semaphore_p(self(s)->stream_, name))
                          self(s)->cancel();
                      },
                      this};
  t.glSemaphoreVCR = {[](void* s, GLuint name) {
                        if (!self(s)->refuse_inside("glSemaphoreVCR"))
                          self(s)->scheduler_.semaphore_v(self(s)->stream_, name);
                      },
                      this};
}

bool SessionTable::refuse_inside(const char* call) {
  if (!in_begin_ && !in_list_) return false;
  log_error(stream_.name() + ": " + call +
            (in_begin_ ? " inside glBegin/glEnd" : " while a display list is being compiled") +
            " would switch streams there; ignored");
  return true;
}

void SessionTable::cancel() {
  cancelled_ = true;
  fill_zero(table_);
}

void SessionTable::create_window(GLuint id, GLuint visual, GLsizei w, GLsizei h) {
  if (id == 0 || id >= kMaxClientWindow) {
    log_error(stream_.name() + ": crWindowCreate(window " + std::to_string(id) +
              "): window ids are 1 to " + std::to_string(kMaxClientWindow - 1) + "; ignored");
    return;
  }
  if (windows_.count(id)) {
    log_error(stream_.name() + ": crWindowCreate(window " + std::to_string(id) +
              "): the client has that window already; ignored");
    return;
  }
  windows_[id] = {0, visual, w, h};
}

GLuint SessionTable::window(GLuint id, const char* call) {
  auto it = windows_.find(id);
  if (it == windows_.end()) {
    log_error(stream_.name() + ": " + call + ": window " + std::to_string(id) +
              " was never created; ignored");
    return 0;
  }
  ClientWindow& w = it->second;
  if (!w.server) {
    w.server = scheduler_.attach_window(stream_, "window " + std::to_string(id), id, w.visual,
                                        w.width, w.height, -1, nullptr);
  }
  return w.server;
}

void SessionTable::window_tile(GLuint id, GLint tile, GLint x, GLint y, GLsizei w, GLsizei h) {
  auto it = windows_.find(id);
  if (it != windows_.end() && !it->second.server && tile >= 0) {
    ClientWindow& cw = it->second;
    GLint rect[4] = {x, y, w, h};
    cw.server = scheduler_.attach_window(stream_, "tile " + std::to_string(tile), id, cw.visual,
                                         cw.width, cw.height, tile, rect);
    return;
  }
  if (GLuint sid = window(id, "crWindowTile")) head_.crWindowTile(sid, tile, x, y, w, h);
}

void SessionTable::destroy_window(GLuint id) {
  auto it = windows_.find(id);
  if (it == windows_.end()) {
    log_error(stream_.name() + ": crWindowDestroy: window " + std::to_string(id) +
              " was never created; ignored");
    return;
  }
  GLuint sid = it->second.server;
  windows_.erase(it);
  if (sid) scheduler_.detach_window(stream_, sid);
}

GLuint SessionTable::context(GLuint id, const char* call) {
  if (id == 0) return 0;
  auto it = contexts_.find(id);
  if (it != contexts_.end()) return it->second;
  log_error(stream_.name() + ": " + call + ": context " + std::to_string(id) +
            " was never created");
  return 0;
}

void SessionTable::create_context(GLuint id, GLuint share, GLuint visual, GLint major, GLint minor,
                                  GLint profile) {
  if (id == 0 || contexts_.count(id)) {
    log_error(stream_.name() + ": crCreateContext(ctx " + std::to_string(id) + "): " +
              (id ? "the client has that context already" : "0 names no context") + "; ignored");
    return;
  }
  GLuint shared = share ? context(share, "crCreateContext (its share context)") : 0;
  GLuint sid = scheduler_.new_context_id();
  contexts_[id] = sid;
  memory_.context_created(id, shared ? share : 0);
  head_.crCreateContext(sid, shared, visual, major, minor, profile);
}

void SessionTable::destroy_context(GLuint id) {
  auto it = contexts_.find(id);
  if (it == contexts_.end()) {
    log_error(stream_.name() + ": crDestroyContext: context " + std::to_string(id) +
              " was never created; ignored");
    return;
  }
  GLuint sid = it->second;
  contexts_.erase(it);
  memory_.context_destroyed(id);
  head_.crDestroyContext(sid);
}

void SessionTable::make_current(GLuint window_id, GLuint read_id, GLuint ctx) {
  if (ctx == 0) {
    head_.crMakeCurrent(0, 0, 0);
    memory_.made_current(0);
    scheduler_.set_current(stream_, false);
    return;
  }
  GLuint sctx = context(ctx, "crMakeCurrent");
  if (window_id == 0 && read_id == 0) {
    // Surfaceless (EGL_KHR_surfaceless_context): the render SPU binds a stand-in.
    if (!sctx) return;
    head_.crMakeCurrent(0, 0, sctx);
    memory_.made_current(ctx);
    scheduler_.set_current(stream_, true);
    return;
  }
  GLuint sw = window(window_id, "crMakeCurrent");
  GLuint sr = read_id == window_id ? sw : window(read_id, "crMakeCurrent (read window)");
  if (!sctx || !sw || !sr) return;  // said why; the binding stays, as the render SPU's would
  head_.crMakeCurrent(sw, sr, sctx);
  memory_.made_current(ctx);
  scheduler_.set_current(stream_, true);
}

void SessionTable::swap(GLuint window_id, GLuint flags) {
  GLuint sid = window(window_id, "crSwapBuffers");
  if (!sid) return;
  if (in_begin_ || in_list_) {
    head_.crSwapBuffers(sid, flags);  // GL's own error; nothing to combine
    return;
  }
  if (!scheduler_.swap(stream_, sid, flags)) cancel();
}

void SessionTable::end() {
  if (cancelled_) table_ = head_;  // the clean-up below must reach the chain
  head_.crMakeCurrent(0, 0, 0);
  scheduler_.set_current(stream_, false);
  for (auto& [id, sid] : contexts_) head_.crDestroyContext(sid);
  contexts_.clear();
  for (auto& [id, w] : windows_)
    if (w.server) scheduler_.detach_window(stream_, w.server);
  windows_.clear();
}

}  // namespace tessera::server
