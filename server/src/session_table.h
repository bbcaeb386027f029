#pragma once

// What one client's decoder calls: the shared chain's table, with the calls that name
// contexts and windows or order streams taken over.
// - Context ids are the client's own; they become server-wide ids here.
// - Windows are shared between clients (Scheduler::attach_window): a window showing a mural
//   tile is "tile T" for every client, one that shows none is "window N" by the client's id.
//   Which of the two only shows at the crWindowTile that tilesort sends right after
//   crWindowCreate, so a window is made at the first call that names it.
// - glBarrier*CR, glSemaphore*CR and crSwapBuffers go to the scheduler, which may park the
//   stream; never inside glBegin/glEnd or a list being compiled, where they are refused.
// - Texture, buffer and renderbuffer storage is charged against the client's memory cap
//   (ClientMemory).
// When the stream is cancelled (the server stops while it waits), every slot is replaced by
// one that does nothing, so the rest of the message being decoded never reaches the chain.

#include <cstdint>
#include <limits>
#include <map>
#include <string>

#include "client_memory.h"
#include "scheduler.h"
#include "tessera/dispatch_table.h"

namespace tessera::server {

class SessionTable {
 public:
  // `errors`: the decoder's, where a GL_OUT_OF_MEMORY of the memory cap waits for the
  // program's glGetError; `memory_cap`: bytes the client's objects may take.
  SessionTable(Scheduler& scheduler, Stream& stream, const DispatchTable& head,
               unpacker::StreamErrors* errors = nullptr,
               std::uint64_t memory_cap = std::numeric_limits<std::uint64_t>::max());
  SessionTable(const SessionTable&) = delete;
  SessionTable& operator=(const SessionTable&) = delete;

  const DispatchTable& table() const { return table_; }
  const ClientMemory& memory() const { return memory_; }
  // Inside glBegin/glEnd or compiling a list: the stream keeps the turn past the message.
  bool keeps_turn() const { return in_begin_ || in_list_; }
  bool cancelled() const { return cancelled_; }
  // The client's clean-up, with the turn held: unbinds, destroys its contexts, leaves its
  // windows.
  void end();

 private:
  struct ClientWindow {
    GLuint server = 0;  // 0 until made
    GLuint visual = 0;
    GLsizei width = 0, height = 0;
  };
  void install();
  // The server's id for a client window, making it when it is still pending; 0 (after
  // saying why) when the client never created it.
  GLuint window(GLuint id, const char* call);
  GLuint context(GLuint id, const char* call);
  bool refuse_inside(const char* call);
  void cancel();

  void create_window(GLuint id, GLuint visual, GLsizei w, GLsizei h);
  void destroy_window(GLuint id);
  void window_tile(GLuint id, GLint tile, GLint x, GLint y, GLsizei w, GLsizei h);
  void create_context(GLuint id, GLuint share, GLuint visual, GLint major, GLint minor,
                      GLint profile);
  void destroy_context(GLuint id);
  void make_current(GLuint window, GLuint read, GLuint ctx);
  void swap(GLuint window, GLuint flags);

  Scheduler& scheduler_;
  Stream& stream_;
  const DispatchTable& head_;
  DispatchTable table_;
  std::map<GLuint, ClientWindow> windows_;
  std::map<GLuint, GLuint> contexts_;
  bool in_begin_ = false;
  bool in_list_ = false;
  bool compile_only_ = false;  // the list being made is not run (GL_COMPILE)
  bool cancelled_ = false;
  ClientMemory memory_;
};

}  // namespace tessera::server
