// pack: the app-side SPU for one server. GL commands are encoded into a buffer and sent as
// COMMANDS messages; sync commands (they return values or write output) are round trips;
// GLX is answered here: contexts and windows become Tessera's cr* commands, and the program's
// X window is only measured (XGetGeometry), never drawn into.

#include "tessera/net/address.h"
#include "tessera/net/connection.h"
#include "tessera/net/handshake.h"
#include "tessera/net/transport.h"

#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "client_arrays.h"
#include "fb_configs.h"
#include "local_glx.h"
#include "pack_functions.h"
#include "pixel_commands.h"
#include "tessera/log.h"
#include "tessera/packer/generated.h"
#include "tessera/spu/spu.h"

namespace tessera::pack {
namespace {

// GLX tokens (glx.h) this SPU answers; the FBConfig ones are in fb_configs.cpp.
constexpr int kGLX_WIDTH = 0x801D, kGLX_HEIGHT = 0x801E;
constexpr int kGLX_CONTEXT_MAJOR = 0x2091, kGLX_CONTEXT_MINOR = 0x2092,
              kGLX_CONTEXT_PROFILE_MASK = 0x9126;

class ConnectionSink : public packer::Sink {
 public:
  explicit ConnectionSink(net::Connection* c) : c_(c) {}
  void send_commands(std::span<const std::span<const std::byte>> parts) override {
    if (!c_ || broken_) return;
    if (net::Status s = c_->send(net::MessageType::kCommands, parts); !s.is_ok()) {
      broken_ = true;
      log_error("pack: the server connection failed: " + s.message() +
                "; further GL calls are dropped");
    }
  }
  bool broken_ = false;

 private:
  net::Connection* c_;
};

struct ServerWindow {
  GLuint id = 0;
  int width = 0, height = 0;
};

class PackSpu : public Spu, public PackTarget {
 public:
  PackSpu(std::unique_ptr<net::Connection> conn, bool has_server, net::ServerInfo info,
          bool swap_sync)
      : conn_(std::move(conn)),
        sink_(conn_.get()),
        packer_(sink_),
        has_server_(has_server),
        info_(std::move(info)),
        swap_sync_(swap_sync) {
    PackTarget::packer_ = &packer_;
    Refuser& r = refuser_;
    r.fill(table);
    install_generated(table, this);
    install_special();
    install_pixel_commands(table, this, &pixels_);
    arrays_.install(table, &table, &packer_);
    install_glx();
  }
  ~PackSpu() override { shutdown(); }

  void shutdown() override {
    if (done_) return;
    done_ = true;
    packer_.flush();
    if (conn_) {
      (void)conn_->send(net::MessageType::kBye, std::span<const std::byte>());
      conn_->close_gracefully();
    }
  }

  std::uint64_t next_request_id() override { return ++request_id_; }

  ReplyReader round_trip(std::uint64_t id, const char* command) override {
    packer_.flush();
    if (!has_server_ || sink_.broken_) return ReplyReader::none(command);
    for (;;) {
      net::Status s = conn_->receive(reply_);
      if (!s.is_ok()) {
        log_error(std::string("pack: ") + command + ": no reply from the server: " + s.message());
        sink_.broken_ = true;
        return ReplyReader::none(command);
      }
      if (reply_.type == net::MessageType::kError) {
        log_error("pack: the server reported: " + std::string(reply_.text()));
        continue;
      }
      if (reply_.type != net::MessageType::kReply || reply_.bytes().size() < 8) continue;
      std::uint64_t got = 0;
      std::memcpy(&got, reply_.bytes().data(), 8);
      if (got == id) return ReplyReader(reply_.bytes().subspan(8), command);
      log_warn("pack: reply " + std::to_string(got) + " while waiting for " + std::to_string(id));
    }
  }

 private:
  static PackSpu* self(void* s) { return static_cast<PackSpu*>(s); }

  void install_special() {
    table.glGetString = {
        [](void* s, GLenum name) -> const GLubyte* { return self(s)->get_string(name); }, this};
    table.glGetStringi = {[](void* s, GLenum name, GLuint i) -> const GLubyte* {
                            auto& ext = self(s)->extension_list();
                            if (name != 0x1F03 || i >= ext.size()) return nullptr;
                            return reinterpret_cast<const GLubyte*>(ext[i].c_str());
                          },
                          this};
    // The client owns object names (DESIGN decision 7): no round trip, and every server of a
    // wall will use the same names. The compatibility profile accepts names it did not hand
    // out itself.
    table.glGenLists = {[](void* s, GLsizei n) -> GLuint {
                          if (n <= 0) return 0;
                          GLuint first = self(s)->next_list_;
                          self(s)->next_list_ += static_cast<GLuint>(n);
                          return first;
                        },
                        this};
    table.glGenTextures = {[](void* s, GLsizei n, GLuint* out) {
                             for (GLsizei i = 0; i < n; ++i) out[i] = self(s)->next_texture_++;
                           },
                           this};
    table.glGenBuffers = {[](void* s, GLsizei n, GLuint* out) {
                            for (GLsizei i = 0; i < n; ++i) out[i] = self(s)->next_buffer_++;
                          },
                          this};
    // The strings go as one block of NUL-terminated strings (crShaderSource).
    table.glShaderSource = {[](void* s, GLuint shader, GLsizei count, const GLchar* const* strings,
                               const GLint* lengths) {
                              std::string joined;
                              for (GLsizei i = 0; strings && i < count; ++i) {
                                if (!strings[i]) continue;
                                if (lengths && lengths[i] >= 0)
                                  joined.append(strings[i], static_cast<std::size_t>(lengths[i]));
                                else
                                  joined.append(strings[i]);
                                joined.push_back('\0');
                              }
                              packer::pack_crShaderSource(self(s)->packer_, shader, count,
                                                          static_cast<GLsizei>(joined.size()),
                                                          joined.data());
                            },
                            this};
    // A callback is a pointer into this process: it stays here. The server's debug messages
    // do not come back over the stream yet, so it is never called; glGetError still reports
    // the server's errors.
    auto keep_callback = [](void*, GLDEBUGPROC, const void*) {};
    table.glDebugMessageCallback = {keep_callback, this};
    table.glDebugMessageCallbackARB = {keep_callback, this};
    table.glDebugMessageCallbackKHR = {keep_callback, this};
    table.glFlush = {[](void* s) {
                       packer::pack_glFlush(self(s)->packer_);
                       self(s)->packer_.flush();
                     },
                     this};
  }

  const std::vector<std::string>& extension_list() {
    if (extension_list_.empty()) {
      size_t at = 0;
      const std::string& e = info_.extensions;
      while (at < e.size()) {
        size_t end = e.find(' ', at);
        if (end == std::string::npos) end = e.size();
        if (end > at) extension_list_.push_back(e.substr(at, end - at));
        at = end + 1;
      }
    }
    return extension_list_;
  }

  const GLubyte* get_string(GLenum name) {
    const std::string* s = nullptr;
    switch (name) {
      case 0x1F00:
        s = &info_.vendor;
        break;
      case 0x1F01:
        s = &info_.renderer;
        break;
      case 0x1F02:
        s = &info_.version;
        break;
      case 0x1F03:
        s = &info_.extensions;
        break;
      case 0x8B8C:
        s = &info_.shading_language_version;
        break;
      default:
        return nullptr;
    }
    return reinterpret_cast<const GLubyte*>(s->c_str());
  }

  // GLX, answered here.
  void install_glx() {
    DispatchTable& t = table;
    glx::install_identity(t);
    t.glXChooseVisual = {[](void*, Display* d, int screen, int*) -> XVisualInfo* {
                           return glx::default_visual(d, screen);
                         },
                         this};
    t.glXGetConfig = {[](void* s, Display* d, XVisualInfo*, int attrib, int* v) -> int {
                        *v = self(s)->configs_.richest().attrib(attrib, visual_id(d));
                        return 0;
                      },
                      this};
    t.glXChooseFBConfig = {[](void* s, Display*, int, const int* a, int* n) -> GLXFBConfig* {
                             return self(s)->configs_.choose(a, n);
                           },
                           this};
    t.glXGetFBConfigs = {
        [](void* s, Display*, int, int* n) -> GLXFBConfig* { return self(s)->configs_.all(n); },
        this};
    t.glXGetFBConfigAttrib = {[](void* s, Display* d, GLXFBConfig c, int attrib, int* v) -> int {
                                const FbConfig* f = self(s)->configs_.find(c);
                                if (!f) return 9;  // GLX_BAD_FBCONFIG
                                *v = f->attrib(attrib, visual_id(d));
                                return 0;
                              },
                              this};
    t.glXGetVisualFromFBConfig = {[](void*, Display* d, GLXFBConfig) -> XVisualInfo* {
                                    return glx::default_visual(d, DefaultScreen(d));
                                  },
                                  this};
    t.glXCreateContext = {
        [](void* s, Display*, XVisualInfo*, GLXContext share, Bool) -> GLXContext {
          return self(s)->create_context(self(s)->configs_.richest(), share, 0, 0, 0);
        },
        this};
    t.glXCreateNewContext = {
        [](void* s, Display*, GLXFBConfig c, int, GLXContext share, Bool) -> GLXContext {
          return self(s)->create_context(self(s)->config_of(c), share, 0, 0, 0);
        },
        this};
    t.glXCreateContextAttribsARB = {
        [](void* s, Display*, GLXFBConfig c, GLXContext share, Bool, const int* a) -> GLXContext {
          int major = 0, minor = 0, profile = 0;
          for (; a && a[0]; a += 2) {
            if (a[0] == kGLX_CONTEXT_MAJOR) major = a[1];
            if (a[0] == kGLX_CONTEXT_MINOR) minor = a[1];
            if (a[0] == kGLX_CONTEXT_PROFILE_MASK) profile = a[1];
          }
          return self(s)->create_context(self(s)->config_of(c), share, major, minor, profile);
        },
        this};
    t.glXDestroyContext = {[](void* s, Display*, GLXContext c) {
                             packer::pack_crDestroyContext(self(s)->packer_, ctx_id(c));
                           },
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
    t.glXSwapBuffers = {[](void* s, Display* d, GLXDrawable w) { self(s)->swap(d, w); }, this};
    t.glXGetCurrentContext = {[](void* s) -> GLXContext { return self(s)->cur_ctx_; }, this};
    t.glXGetCurrentDrawable = {[](void* s) -> GLXDrawable { return self(s)->cur_draw_; }, this};
    t.glXGetCurrentReadDrawable = {[](void* s) -> GLXDrawable { return self(s)->cur_read_; }, this};
    t.glXGetCurrentDisplay = {[](void* s) -> Display* { return self(s)->cur_dpy_; }, this};
    t.glXWaitGL = {[](void* s) { self(s)->finish(); }, this};
    t.glXWaitX = {[](void*) {}, this};
    t.glXCreateWindow = {
        [](void*, Display*, GLXFBConfig, Window w, const int*) -> GLXWindow { return w; }, this};
    t.glXDestroyWindow = {[](void*, Display*, GLXWindow) {}, this};
    t.glXQueryDrawable = {[](void*, Display* d, GLXDrawable w, int attr, unsigned int* v) {
                            int x, y;
                            unsigned width = 0, height = 0, border, depth;
                            ::Window root;
                            XGetGeometry(d, w, &root, &x, &y, &width, &height, &border, &depth);
                            *v = attr == kGLX_WIDTH ? width : attr == kGLX_HEIGHT ? height : 0;
                          },
                          this};
  }

  static GLuint ctx_id(GLXContext c) {
    return static_cast<GLuint>(reinterpret_cast<std::uintptr_t>(c));
  }

  const FbConfig& config_of(GLXFBConfig c) const {
    const FbConfig* f = configs_.find(c);
    return f ? *f : configs_.richest();
  }

  static int visual_id(Display* d) {
    XVisualInfo* vi = glx::default_visual(d, d ? DefaultScreen(d) : 0);
    int id = vi ? static_cast<int>(vi->visualid) : 0;
    if (vi) XFree(vi);
    return id;
  }

  GLXContext create_context(const FbConfig& config, GLXContext share, int major, int minor,
                            int profile) {
    GLuint id = ++next_ctx_;
    // The server's window takes the buffers of the first context made current in it.
    context_visual_[id] = config.visual_bits();
    packer::pack_crCreateContext(packer_, id, ctx_id(share), config.visual_bits(), major, minor,
                                 profile);
    // The handle is the id itself: the faker only compares handles, nothing dereferences it.
    return reinterpret_cast<GLXContext>(static_cast<std::uintptr_t>(id));
  }

  ServerWindow& window_for(Display* d, GLXDrawable drawable, GLuint visual) {
    ServerWindow& w = windows_[drawable];
    int x, y;
    unsigned width = 0, height = 0, border, depth;
    ::Window root;
    if (d && drawable) XGetGeometry(d, drawable, &root, &x, &y, &width, &height, &border, &depth);
    if (!w.id) {
      w.id = ++next_window_;
      w.width = static_cast<int>(width);
      w.height = static_cast<int>(height);
      packer::pack_crWindowCreate(packer_, w.id, visual, w.width, w.height);
    } else if (static_cast<int>(width) != w.width || static_cast<int>(height) != w.height) {
      // The server's window follows the program's.
      w.width = static_cast<int>(width);
      w.height = static_cast<int>(height);
      packer::pack_crWindowSize(packer_, w.id, w.width, w.height);
    }
    return w;
  }

  Bool make_current(Display* d, GLXDrawable draw, GLXDrawable read, GLXContext c) {
    if (!c) {
      packer::pack_crMakeCurrent(packer_, 0, 0, 0);
    } else {
      GLuint visual = context_visual_[ctx_id(c)];
      GLuint w = window_for(d, draw, visual).id;
      GLuint r = read == draw ? w : window_for(d, read, visual).id;
      packer::pack_crMakeCurrent(packer_, w, r, ctx_id(c));
    }
    cur_dpy_ = d;
    cur_draw_ = c ? draw : 0;
    cur_read_ = c ? read : 0;
    cur_ctx_ = c;
    return True;
  }

  void swap(Display* d, GLXDrawable drawable) {
    GLuint w = window_for(d, drawable, configs_.richest().visual_bits()).id;
    packer::pack_crSwapBuffers(packer_, w, 0);
    // Sync on swap: the program does not run ahead of what the server has drawn.
    if (swap_sync_) {
      finish();
    } else {
      packer_.flush();
    }
  }

  void finish() {
    std::uint64_t id = next_request_id();
    packer::pack_glFinish(packer_, id);
    round_trip(id, "glFinish");
  }

  std::unique_ptr<net::Connection> conn_;
  ConnectionSink sink_;
  packer::Packer packer_;
  bool has_server_;
  net::ServerInfo info_;
  bool swap_sync_;
  bool done_ = false;
  Refuser refuser_{"cannot be sent through the stream yet (see docs/wire-format.md)"};
  std::uint64_t request_id_ = 0;
  net::Message reply_;
  GLuint next_ctx_ = 0, next_window_ = 0;
  GLuint next_list_ = 1, next_texture_ = 1, next_buffer_ = 1;
  std::vector<std::string> extension_list_;
  ClientArrays arrays_;
  PixelState pixels_;
  std::map<GLXDrawable, ServerWindow> windows_;
  FbConfigs configs_;
  std::map<GLuint, GLuint> context_visual_;  // context id -> visual bits of its config
  Display* cur_dpy_ = nullptr;
  GLXDrawable cur_draw_ = 0, cur_read_ = 0;
  GLXContext cur_ctx_ = nullptr;
};

const OptionSpec kOptions[] = {
    {"server", OptionType::kString, "tcp://127.0.0.1:7000",
     "where the stream goes: tcp://HOST:PORT, unix:///PATH, file:///PATH (a recording), null:"},
    {"secret_file", OptionType::kString, "", "file holding the shared secret (default: none)"},
    {"compress", OptionType::kEnum, "auto", "zstd: auto (only off this machine), on, off",
     "auto|on|off"},
    {"swap_sync", OptionType::kBool, "true",
     "wait at every glXSwapBuffers until the server has drawn the frame"},
};

std::unique_ptr<Spu> create(const SpuArgs& args, std::string* error) {
  const std::string& where = args.options.get_string("server");
  auto addr = net::parse_address(where);
  if (!addr) {
    *error = "server '" + where + "': " + addr.status().message();
    return nullptr;
  }
  auto transport = net::connect_transport(addr.value(), std::chrono::milliseconds(10000));
  if (!transport) {
    *error = "cannot reach the server '" + where + "': " + transport.status().message();
    return nullptr;
  }
  auto conn = std::make_unique<net::Connection>(std::move(transport.value()));
  bool has_server = addr.value().kind == net::TransportKind::kTcp ||
                    addr.value().kind == net::TransportKind::kUnix;
  net::ServerInfo info;
  if (has_server) {
    std::vector<std::byte> secret;
    const std::string& sf = args.options.get_string("secret_file");
    if (!sf.empty()) {
      auto s = net::read_secret_file(sf);
      if (!s) {
        *error = s.status().message();
        return nullptr;
      }
      secret = std::move(s.value());
    }
    const std::string& c = args.options.get_string("compress");
    bool zstd = c == "on" || (c == "auto" && !conn->is_local());
    auto welcome = net::client_handshake(*conn, secret, "pack", zstd);
    if (!welcome) {
      *error = "handshake with '" + where + "' failed: " + welcome.status().message();
      return nullptr;
    }
    info = std::move(welcome.value());
  } else {
    info.vendor = "Tessera";
    info.renderer = "Tessera recording (no server)";
    info.version = "2.1";
    info.shading_language_version = "1.20";
  }
  return std::make_unique<PackSpu>(std::move(conn), has_server, std::move(info),
                                   args.options.get_bool("swap_sync"));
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
