// pack: the app-side SPU for one server. GL commands are encoded into a buffer and sent as
// COMMANDS messages; sync commands (they return values or write output) are round trips;
// GLX is answered here: contexts and windows become Tessera's cr* commands, and the program's
// X window is only measured (XGetGeometry), never drawn into.

#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "client_arrays.h"
#include "client_side.h"
#include "glx_frontend.h"
#include "pack_functions.h"
#include "pixel_commands.h"
#include "server_connect.h"
#include "tessera/log.h"
#include "tessera/packer/generated.h"
#include "tessera/spu/spu.h"

namespace tessera::pack {
namespace {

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

class PackSpu : public Spu, public PackTarget, public GlxFrontend {
 public:
  PackSpu(ServerStream stream, bool swap_sync)
      : conn_(std::move(stream.conn)),
        sink_(conn_.get()),
        packer_(sink_),
        has_server_(stream.has_server),
        info_(std::move(stream.info)),
        swap_sync_(swap_sync) {
    PackTarget::packer_ = &packer_;
    Refuser& r = refuser_;
    r.fill(table);
    install_generated(table, this);
    install_special();
    install_pixel_commands(table, this, &pixels_);
    arrays_.install(table, &table, &packer_);
    install_glx(table);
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

  // For perf: what went to the server and came back.
  void connections(std::vector<ConnectionCounters>* out) const override {
    if (!conn_) return;
    net::ConnectionStats s = conn_->stats();
    out->push_back({conn_->peer(), s.messages_sent, s.messages_received, s.bytes_sent_raw,
                    s.bytes_sent_wire, s.bytes_received_raw, s.bytes_received_wire});
  }

  std::uint64_t next_request_id() override { return ++request_id_; }

  ReplyReader round_trip(std::uint64_t id, const char* command) override {
    packer_.flush();
    if (!has_server_ || sink_.broken_) return ReplyReader::none(command);
    std::span<const std::byte> payload;
    std::string error;
    if (!wait_for_reply(*conn_, id, &reply_, &payload, &error)) {
      log_error(std::string("pack: ") + command + ": no reply from the server: " + error);
      sink_.broken_ = true;
      return ReplyReader::none(command);
    }
    return ReplyReader(payload, command);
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
    install_client_side(table, this, &names_);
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

  GLXContext create_context(const FbConfig& config, GLXContext share, int major, int minor,
                            int profile) override {
    GLuint id = ++next_ctx_;
    // The server's window takes the buffers of the first context made current in it.
    context_visual_[id] = config.visual_bits();
    packer::pack_crCreateContext(packer_, id, ctx_id(share), config.visual_bits(), major, minor,
                                 profile);
    return reinterpret_cast<GLXContext>(static_cast<std::uintptr_t>(id));
  }

  void destroy_context(GLXContext c) override { packer::pack_crDestroyContext(packer_, ctx_id(c)); }

  ServerWindow& window_for(Display* d, GLXDrawable drawable, GLuint visual) {
    ServerWindow& w = windows_[drawable];
    int width = 0, height = 0;
    drawable_size(d, drawable, &width, &height);
    if (!w.id) {
      w.id = ++next_window_;
      w.width = width;
      w.height = height;
      packer::pack_crWindowCreate(packer_, w.id, visual, w.width, w.height);
    } else if (width != w.width || height != w.height) {
      // The server's window follows the program's.
      w.width = width;
      w.height = height;
      packer::pack_crWindowSize(packer_, w.id, w.width, w.height);
    }
    return w;
  }

  void make_current_on_wire(Display* d, GLXDrawable draw, GLXDrawable read, GLXContext c) override {
    if (!c) {
      packer::pack_crMakeCurrent(packer_, 0, 0, 0);
    } else {
      GLuint visual = context_visual_[ctx_id(c)];
      GLuint w = window_for(d, draw, visual).id;
      GLuint r = read == draw ? w : window_for(d, read, visual).id;
      packer::pack_crMakeCurrent(packer_, w, r, ctx_id(c));
    }
  }

  void swap(Display* d, GLXDrawable drawable) override {
    GLuint w = window_for(d, drawable, configs_.richest().visual_bits()).id;
    packer::pack_crSwapBuffers(packer_, w, 0);
    // Sync on swap: the program does not run ahead of what the server has drawn.
    if (swap_sync_) {
      finish();
    } else {
      packer_.flush();
    }
  }

  void finish() override {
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
  ClientNames names_;
  std::vector<std::string> extension_list_;
  ClientArrays arrays_;
  PixelState pixels_;
  std::map<GLXDrawable, ServerWindow> windows_;
  std::map<GLuint, GLuint> context_visual_;  // context id -> visual bits of its config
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
  ServerStream stream;
  if (!open_server_stream(args.options.get_string("server"), args.options.get_string("secret_file"),
                          args.options.get_string("compress"), "pack", &stream, error))
    return nullptr;
  return std::make_unique<PackSpu>(std::move(stream), args.options.get_bool("swap_sync"));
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
