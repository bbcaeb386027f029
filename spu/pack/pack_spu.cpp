// pack: the app-side SPU for one server. GL commands are encoded into a buffer and sent as
// COMMANDS messages; sync commands (they return values or write output) are round trips;
// GLX is answered here: contexts and windows become Tessera's cr* commands. The program's X
// window is measured (XGetGeometry) and, after a swap, shows the frame the server drew
// (window_show.h).
//
// Threads. Every thread that makes a context current has its own worker: its own buffer,
// pixel-store state, client arrays and dispatch table (the faker keeps the current table
// per thread). The workers share the one connection: a buffer goes out whole under the
// connection's lock, preceded by the sender's crMakeCurrent when another thread sent last,
// so the server sees each thread's commands in its own context.

#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <array>
#include <atomic>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "begin_end.h"
#include "client_arrays.h"
#include "client_side.h"
#include "glx_frontend.h"
#include "pack_functions.h"
#include "pixel_commands.h"
#include "render_mode.h"
#include "server_connect.h"
#include "tessera/command_list.h"
#include "tessera/log.h"
#include "tessera/packer/generated.h"
#include "tessera/spu/spu.h"
#include "tessera/text.h"
#include "window_show.h"

namespace tessera::pack {
namespace {

struct ServerWindow {
  GLuint id = 0;
  int width = 0, height = 0;
};

class Worker;

// What the threads of one program share: the connection and the names of server objects.
struct Shared {
  std::recursive_mutex mu;  // the connection, the maps below, and who sent last
  std::unique_ptr<net::Connection> conn;
  bool has_server = false;
  bool broken = false;
  net::ServerInfo info;
  std::vector<std::string> extensions;
  std::vector<std::string> core_extensions;  // empty: a core context answers as the others
  std::vector<std::string> es_extensions;
  bool swap_sync = true;
  const Worker* last_sender = nullptr;
  std::atomic<std::uint64_t> request_id{0};
  net::Message reply;
  GLuint next_ctx = 0, next_window = 0;
  NameCounters names;  // for calls with no context current
  SyncObjects syncs;
  std::map<GLXDrawable, ServerWindow> windows;
  // What the client keeps of each context it made, by id.
  struct Context {
    GLuint visual = 0;  // the visual bits of its config
    bool core = false, es = false;
    bool release_none = false;  // its release does not flush
    // Its share group's names: GL gives contexts that share nothing names of their own, and
    // programs count on it (piglit's glx-multi-context-ib-1 binds the first context's buffer
    // names in the second, meaning the second's own buffers).
    std::shared_ptr<NameCounters> names;
  };
  std::map<GLuint, Context> contexts;
  SpuHost* host = nullptr;
  std::mutex show_mu;  // the program's windows are shown one thread at a time
  std::unique_ptr<WindowShow> show;
  // GLX pixmaps' pictures go into their X pixmaps whatever `show` says: that is GL's meaning.
  WindowShow pixmaps{true, 0, "a GLX pixmap"};
  GlxDrawables glx_drawables;
  // The connection failed or the server gave the stream up: say so once, and tell the host.
  void lost(const std::string& why) {
    if (broken) return;
    broken = true;
    log_error("pack: " + why + "; further GL calls are dropped");
    if (host) host->stream_lost("pack: " + why);
  }
};

// One thread's encoder: its buffer goes to the shared connection.
class WorkerSink : public packer::Sink {
 public:
  WorkerSink(Shared& sh, const Worker& w) : sh_(sh), w_(w) {}
  void send_commands(std::span<const std::span<const std::byte>> parts) override;

 private:
  Shared& sh_;
  const Worker& w_;
  // The binding at the end of what this thread last sent, so at the start of what it has
  // not sent yet: what the server must switch to before this thread's next commands when
  // another thread's came last. Not the worker's bound_*, which is already the next
  // context's once a context is let go without a flush (GLX_ARB_context_flush_control)
  // while its commands wait.
  GLuint sent_window_ = 0, sent_read_ = 0, sent_ctx_ = 0;
};

class Worker : public PackTarget, public GlxFrontend {
 public:
  explicit Worker(Shared& sh) : sh_(sh), sink_(sh, *this), packer_(sink_) {
    PackTarget::packer_ = &packer_;
    share_drawables(&sh_.glx_drawables);
    refuser_.raise_gl_errors();
    refuser_.fill(table);
    install_generated(table, this);
    install_special();
    install_pixel_commands(table, this, &pixels_);
    arrays_.upload_client_draws(true);
    arrays_.report_errors_to(&refuser_);
    arrays_.install(table, &table, &packer_);
    render_mode_.install(table, &table, [this] { return bound_ctx; });
    install_persistent_flush(table, &names_);
    install_glx(table);
    wrap_pixmap_flushes(table);
    refuser_.alias_refused(table);
    below_guard_ = table;
    arrays_.output_to(&below_guard_);
    begin_end_.install(table, &refuser_);
    // A refused call is the program's GL error, reported before the server's.
    get_error_ = table.glGetError;
    table.glGetError = {[](void* s) -> GLenum {
                          if (GLenum e = self(s)->refuser_.take_gl_error()) return e;
                          return self(s)->get_error_();
                        },
                        this};
  }

  DispatchTable table{};
  // The binding this thread last made current on the wire.
  GLuint bound_window = 0, bound_read = 0, bound_ctx = 0;
  bool es_ = false;  // the current context is an OpenGL ES one: its strings are ES's

  void flush() { packer_.flush(); }
  const DispatchTable& below_guard() const { return below_guard_; }

  std::uint64_t next_request_id() override { return ++sh_.request_id; }

  ReplyReader round_trip(std::uint64_t id, const char* command) override {
    std::lock_guard lock(sh_.mu);
    packer_.flush();
    if (!sh_.has_server || sh_.broken) return ReplyReader::none(command);
    std::span<const std::byte> payload;
    std::string error;
    if (!wait_for_reply(*sh_.conn, id, &sh_.reply, &payload, &error)) {
      sh_.lost(std::string(command) + ": no reply from the server: " + error);
      return ReplyReader::none(command);
    }
    // Read before the lock goes: the reply buffer is shared.
    reply_copy_.assign(payload.begin(), payload.end());
    return ReplyReader(reply_copy_, command);
  }

 private:
  static Worker* self(void* s) { return static_cast<Worker*>(s); }

  void install_special() {
    table.glGetString = {
        [](void* s, GLenum name) -> const GLubyte* { return self(s)->get_string(name); }, this};
    table.glGetStringi = {
        [](void* s, GLenum name, GLuint i) -> const GLubyte* {
          const Shared& sh = self(s)->sh_;
          bool core = self(s)->names_.core && !sh.info.core_version.empty();
          auto& ext = self(s)->es_ ? sh.es_extensions : core ? sh.core_extensions : sh.extensions;
          if (name != 0x1F03 || i >= ext.size()) return nullptr;
          return reinterpret_cast<const GLubyte*>(ext[i].c_str());
        },
        this};
    names_.counters = &sh_.names;
    names_.syncs = &sh_.syncs;
    install_client_side(table, this, &names_, &refuser_);
    table.glFlush = {[](void* s) {
                       packer::pack_glFlush(self(s)->packer_);
                       self(s)->packer_.flush();
                     },
                     this};
  }

  const GLubyte* get_string(GLenum name) {
    const std::string* s = server_string(sh_.info, name, names_.core, es_);
    return s ? reinterpret_cast<const GLubyte*>(s->c_str()) : nullptr;
  }

  GLXContext create_context(const FbConfig& config, GLXContext share, int major, int minor,
                            int profile) override {
    const bool es = es_profile(profile);
    if (es ? !server_makes_es(sh_.info, major, minor)
           : !server_makes(sh_.info, major, minor, core_profile(major, minor, profile)))
      return nullptr;
    GLuint id;
    {
      std::lock_guard lock(sh_.mu);
      id = ++sh_.next_ctx;
      Shared::Context& made = sh_.contexts[id];
      // The server's window takes the buffers of the first context made current in it.
      made.visual = config.visual_bits();
      made.core = core_profile(major, minor, profile);
      made.es = es;
      made.release_none = releases_without_flush(profile);
      auto group = share ? sh_.contexts.find(ctx_id(share)) : sh_.contexts.end();
      made.names =
          group != sh_.contexts.end() ? group->second.names : std::make_shared<NameCounters>();
    }
    packer::pack_crCreateContext(packer_, id, ctx_id(share), config.visual_bits(), major, minor,
                                 profile);
    // Another thread may make it current next: the server must know it before then.
    packer_.flush();
    return reinterpret_cast<GLXContext>(static_cast<std::uintptr_t>(id));
  }

  void destroy_context(GLXContext c) override {
    packer::pack_crDestroyContext(packer_, ctx_id(c));
    packer_.flush();
  }

  void released(GLXContext old) override {
    {
      std::lock_guard lock(sh_.mu);
      auto it = sh_.contexts.find(ctx_id(old));
      if (it != sh_.contexts.end() && it->second.release_none) return;
    }
    packer_.flush();
  }

  GLuint window_for(Display* d, GLXDrawable drawable, GLuint visual) {
    visual = server_visual(drawable, visual);
    int width = 0, height = 0;
    drawable_size(d, drawable, &width, &height);
    std::lock_guard lock(sh_.mu);
    ServerWindow& w = sh_.windows[drawable];
    if (!w.id) {
      w.id = ++sh_.next_window;
      w.width = width;
      w.height = height;
      packer::pack_crWindowCreate(packer_, w.id, visual, w.width, w.height);
      packer_.flush();  // windows are shared by every thread
    } else if (width != w.width || height != w.height) {
      // The server's window follows the program's.
      w.width = width;
      w.height = height;
      packer::pack_crWindowSize(packer_, w.id, w.width, w.height);
    }
    return w.id;
  }

  void make_current_on_wire(Display* d, GLXDrawable draw, GLXDrawable read, GLXContext c) override {
    if (!c) {
      bound_window = bound_read = bound_ctx = 0;
      names_.core = false;
      names_.counters = &sh_.names;
      es_ = false;
    } else {
      Shared::Context known;
      {
        std::lock_guard lock(sh_.mu);
        auto it = sh_.contexts.find(ctx_id(c));
        if (it != sh_.contexts.end()) known = it->second;
      }
      const GLuint visual = known.visual;
      names_.counters = known.names ? known.names.get() : &sh_.names;
      es_ = known.es;
      // ES refuses a texture view of a name it did not make, as a core profile does.
      names_.core = known.core || es_;
      // No drawable (EGL_KHR_surfaceless_context, GLX 1.3's None): window 0, which the
      // server binds to a stand-in of its own.
      bound_window = draw ? window_for(d, draw, visual) : 0;
      bound_read = read == draw ? bound_window : read ? window_for(d, read, visual) : 0;
      bound_ctx = ctx_id(c);
    }
    packer::pack_crMakeCurrent(packer_, bound_window, bound_read, bound_ctx);
  }

  void swap(Display* d, GLXDrawable drawable) override {
    GLuint w = window_for(d, drawable, configs_.richest().visual_bits());
    packer::pack_crSwapBuffers(packer_, w, 0);
    // Sync on swap: the program does not run ahead of what the server has drawn.
    if (sh_.swap_sync) {
      finish();
    } else {
      packer_.flush();
    }
    show(d, drawable, w);
  }

  // The frame just swapped, read back and put into the program's window.
  void show(Display* d, GLXDrawable drawable, GLuint window) {
    std::lock_guard show_lock(sh_.show_mu);
    if (!sh_.show || is_pbuffer(drawable) || !sh_.show->due()) return;
    int width, height;
    {
      std::lock_guard lock(sh_.mu);
      if (!sh_.has_server || sh_.broken) return;
      width = sh_.windows[drawable].width;
      height = sh_.windows[drawable].height;
    }
    if (width < 1 || height < 1) return;
    frame_.resize(std::size_t(width) * std::size_t(height));
    if (!below_guard_.crReadFrame(window, width, height, frame_.data())) return;
    // The server's window has the program's window's size (window_for keeps them equal).
    sh_.show->put(d ? DisplayString(d) : nullptr, std::uint32_t(drawable),
                  reinterpret_cast<const std::uint8_t*>(frame_.data()), width, height, width,
                  height);
  }

  void put_pixmap(Display* d, GLXDrawable drawable, const GlxDrawables::Pixmap& px) override {
    GLuint window;
    {
      std::lock_guard lock(sh_.mu);
      auto it = sh_.windows.find(drawable);
      if (it == sh_.windows.end() || !sh_.has_server || sh_.broken) return;
      window = it->second.id;
    }
    // A swap of the pixmap's single-buffered server window keeps its one buffer as the
    // window's picture; crReadFrame (a round trip) brings it after everything drawn before.
    packer::pack_crSwapBuffers(packer_, window, 0);
    frame_.resize(std::size_t(px.width) * std::size_t(px.height));
    if (frame_.empty() || !below_guard_.crReadFrame(window, px.width, px.height, frame_.data()))
      return;
    std::lock_guard show_lock(sh_.show_mu);
    sh_.pixmaps.put_pixmap(d ? DisplayString(d) : nullptr, std::uint32_t(px.x),
                           reinterpret_cast<const std::uint8_t*>(frame_.data()), px.width,
                           px.height, px.width, px.height);
  }

  void finish() override {
    std::uint64_t id = next_request_id();
    packer::pack_glFinish(packer_, id);
    round_trip(id, "glFinish");
  }

  bool makes_es() const override { return server_makes_es(sh_.info, 2, 0); }
  const net::ServerInfo& server_info() const override { return sh_.info; }

  void drawable_destroyed(GLXDrawable drawable) override {
    GLuint id;
    {
      std::lock_guard lock(sh_.mu);
      auto it = sh_.windows.find(drawable);
      if (it == sh_.windows.end()) return;  // never drawn in
      id = it->second.id;
      sh_.windows.erase(it);
    }
    // The server keeps it while a context has it current, as GLX does.
    packer::pack_crWindowDestroy(packer_, id);
    packer_.flush();
  }

  Shared& sh_;
  WorkerSink sink_;
  packer::Packer packer_;
  Refuser refuser_{"cannot be sent through the stream yet (see docs/wire-format.md)"};
  ClientNames names_;
  ClientArrays arrays_;
  RenderModeClient render_mode_;
  BeginEndGuard begin_end_;
  DispatchTable below_guard_{};
  PixelState pixels_;
  decltype(DispatchTable::glGetError) get_error_{};
  std::vector<std::byte> reply_copy_;
  std::vector<GLuint> frame_;
};

// The switch to the sender's context, as encoded commands.
class BytesSink : public packer::Sink {
 public:
  void send_commands(std::span<const std::span<const std::byte>> parts) override {
    for (auto p : parts) bytes.insert(bytes.end(), p.begin(), p.end());
  }
  std::vector<std::byte> bytes;
};

void WorkerSink::send_commands(std::span<const std::span<const std::byte>> parts) {
  std::lock_guard lock(sh_.mu);
  if (!sh_.conn || sh_.broken) return;
  std::vector<std::span<const std::byte>> all;
  BytesSink prefix;
  if (sh_.last_sender && sh_.last_sender != &w_) {
    packer::Packer p(prefix, 256);
    packer::pack_crMakeCurrent(p, sent_window_, sent_read_, sent_ctx_);
    p.flush();
    all.push_back(prefix.bytes);
  }
  sh_.last_sender = &w_;
  sent_window_ = w_.bound_window;
  sent_read_ = w_.bound_read;
  sent_ctx_ = w_.bound_ctx;
  all.insert(all.end(), parts.begin(), parts.end());
  if (net::Status s = sh_.conn->send(net::MessageType::kCommands, all); !s.is_ok())
    sh_.lost("the server connection failed: " + s.message());
}

// GLX calls come through the SPU's own table whatever the thread: each goes on to the
// calling thread's worker.
class PackSpu;
struct GlxEntry {
  PackSpu* spu;
  std::size_t slot;
};

class PackSpu : public Spu {
 public:
  PackSpu(ServerStream stream, bool swap_sync, std::unique_ptr<WindowShow> show, SpuHost& host)
      : owner_(std::this_thread::get_id()) {
    sh_.host = &host;
    sh_.show = std::move(show);
    sh_.conn = std::move(stream.conn);
    sh_.has_server = stream.has_server;
    sh_.info = std::move(stream.info);
    sh_.swap_sync = swap_sync;
    sh_.extensions = split(sh_.info.extensions, ' ');
    sh_.core_extensions = split(sh_.info.core_extensions, ' ');
    sh_.es_extensions = split(sh_.info.es_extensions, ' ');
    first_ = std::make_unique<Worker>(sh_);
    table = first_->table;
    route_glx_by_thread();
  }
  ~PackSpu() override { shutdown(); }

  void shutdown() override {
    if (done_) return;
    done_ = true;
    std::lock_guard lock(sh_.mu);
    first_->flush();
    for (auto& [id, w] : others_) w->flush();
    if (sh_.conn) {
      (void)sh_.conn->send(net::MessageType::kBye, std::span<const std::byte>());
      sh_.conn->close_gracefully();
    }
  }

  const DispatchTable* thread_table() override { return &worker()->table; }
  // Below the begin/end guard, which wraps refused slots too.
  bool refuses(std::size_t slot) const override {
    return Refuser::refuses(first_->below_guard(), slot);
  }

  // For perf: what went to the server and came back.
  void connections(std::vector<ConnectionCounters>* out) const override {
    if (!sh_.conn) return;
    net::ConnectionStats s = sh_.conn->stats();
    out->push_back({sh_.conn->peer(), s.messages_sent, s.messages_received, s.bytes_sent_raw,
                    s.bytes_sent_wire, s.bytes_received_raw, s.bytes_received_wire});
  }

  Worker* worker() {
    if (std::this_thread::get_id() == owner_) return first_.get();
    std::lock_guard lock(sh_.mu);
    std::unique_ptr<Worker>& w = others_[std::this_thread::get_id()];
    if (!w) w = std::make_unique<Worker>(sh_);
    return w.get();
  }

 private:
  template <class S>
  struct Thunk;
  template <class R, class... A>
  struct Thunk<Slot<R, A...>> {
    static R call(void* self, A... a) {
      auto* e = static_cast<GlxEntry*>(self);
      const RawSlot& raw = raw_slots(e->spu->worker()->table)[e->slot];
      Slot<R, A...> s{reinterpret_cast<typename Slot<R, A...>::Fn>(raw.fn), raw.self};
      return s(a...);
    }
  };

  void route_glx_by_thread() {
#define TESSERA_PACK_GLX(i, name)                       \
  if (kCommands[i].flags & CommandInfo::kGlx) {         \
    glx_entries_[i] = GlxEntry{this, i};                \
    table.name.fn = &Thunk<decltype(table.name)>::call; \
    table.name.self = &glx_entries_[i];                 \
  }
    TESSERA_COMMANDS(TESSERA_PACK_GLX)
#undef TESSERA_PACK_GLX
  }

  Shared sh_;
  std::thread::id owner_;
  std::unique_ptr<Worker> first_;
  std::map<std::thread::id, std::unique_ptr<Worker>> others_;
  std::array<GlxEntry, kCommandCount> glx_entries_{};
  bool done_ = false;
};

const OptionSpec kOptions[] = {
    {"server", OptionType::kString, "tcp://127.0.0.1:7000",
     "where the stream goes: tcp://HOST:PORT, unix:///PATH, file:///PATH (a recording), null:"},
    {"secret_file", OptionType::kString, "", "file holding the shared secret (default: none)"},
    {"compress", OptionType::kEnum, "auto", "zstd: auto (only off this machine), on, off",
     "auto|on|off"},
    {"encrypt", OptionType::kEnum, "auto",
     "encrypted channel: auto (only off this machine, with a secret_file), on, off", "auto|on|off"},
    {"swap_sync", OptionType::kBool, "true",
     "wait at every glXSwapBuffers until the server has drawn the frame"},
    {"show", OptionType::kBool, "true",
     "put every frame the server drew into the program's own X window after its swap"},
    {"show_fps", OptionType::kInt, "0",
     "with show: at most this many frames a second (a swap sooner is not shown); 0: all"},
};

std::unique_ptr<Spu> create(const SpuArgs& args, std::string* error) {
  ServerStream stream;
  if (!open_server_stream(args.options.get_string("server"), args.options.get_string("secret_file"),
                          args.options.get_string("compress"), args.options.get_string("encrypt"),
                          "pack", &stream, error))
    return nullptr;
  long long fps = args.options.get_int("show_fps");
  if (fps < 0 || fps > WindowShow::kMaxFps) {
    *error = "pack: show_fps is " + std::to_string(fps) + "; it must be 0 (every swap) to " +
             std::to_string(WindowShow::kMaxFps);
    return nullptr;
  }
  auto show = std::make_unique<WindowShow>(args.options.get_bool("show"), int(fps));
  return std::make_unique<PackSpu>(std::move(stream), args.options.get_bool("swap_sync"),
                                   std::move(show), args.host);
}

const SpuDescriptor kDescriptor{kSpuAbi,
                                kDispatchAbi,
                                "pack",
                                "sends the stream to one server (GLX answered here)",
                                true,
                                kOptions,
                                std::size(kOptions),
                                &create};

}  // namespace
}  // namespace tessera::pack

TESSERA_SPU_EXPORT(tessera::pack::kDescriptor)
