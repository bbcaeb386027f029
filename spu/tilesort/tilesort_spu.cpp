// tilesort: one program's stream split across the servers of a tiled wall (sort-first).
// Every tile has its own connection and server window of the tile's size; a server draws
// its tiles by a viewport offset, so fixed-function and shader transforms come out alike.
// State goes to every server; geometry only where its bounds land; textures, buffer objects
// and display lists are kept here and sent to a server when it first draws with them. See
// docs/architecture.md ("The wall") for what is broadcast and what is sorted.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "begin_end.h"
#include "bounds.h"
#include "client_arrays.h"
#include "client_side.h"
#include "frag_coord.h"
#include "glx_frontend.h"
#include "known_state.h"
#include "level_formats.h"
#include "mural_image.h"
#include "pack_functions.h"
#include "pixel_commands.h"
#include "render_mode.h"
#include "retained.h"
#include "router.h"
#include "server_connect.h"
#include "strip.h"
#include "sync_wrap.h"
#include "tessera/log.h"
#include "tessera/packer/generated.h"
#include "tessera/spu/spu.h"
#include "tessera/text.h"
#include "thread_turns.h"
#include "tiles.h"
#include "window_show.h"

namespace tessera::tilesort {
namespace {

using packer::ReplyReader;

// GL tokens used here.
constexpr GLenum kGL_INVALID_OPERATION = 0x0502;
constexpr GLenum kGL_COMPILE_AND_EXECUTE = 0x1301, kGL_COMPILE = 0x1300;
constexpr GLenum kGL_VIEWPORT = 0x0BA2, kGL_SCISSOR_BOX = 0x0C10;
constexpr GLenum kGL_TEXTURE0 = 0x84C0;
constexpr GLenum kGL_ARRAY_BUFFER = 0x8892, kGL_ELEMENT_ARRAY_BUFFER = 0x8893;
constexpr GLenum kGL_COPY_READ_BUFFER = 0x8F36, kGL_COPY_WRITE_BUFFER = 0x8F37;
constexpr GLenum kGL_VERTEX_ARRAY = 0x8074, kGL_TEXTURE_COORD_ARRAY = 0x8078;
constexpr GLenum kGL_MAX_TEXTURE_UNITS = 0x84E2, kGL_MAX_TEXTURE_COORDS = 0x8871;
constexpr GLenum kGL_FRAMEBUFFER = 0x8D40, kGL_READ_FRAMEBUFFER = 0x8CA8,
                 kGL_DRAW_FRAMEBUFFER = 0x8CA9;
constexpr GLenum kGL_TEXTURE_CUBE_MAP = 0x8513, kGL_CUBE_FACE_FIRST = 0x8515,
                 kGL_CUBE_FACE_LAST = 0x851A;
constexpr GLenum kGL_OBJECT_BBOX_CR = 0x8AF3, kGL_DEFAULT_BBOX_CR = 0x8AF1,
                 kGL_SCREEN_BBOX_CR = 0x8AF2;
constexpr GLenum kGL_MURAL_SIZE_CR = 0x8AF5, kGL_NUM_SERVERS_CR = 0x8AF6, kGL_NUM_TILES_CR = 0x8AF7,
                 kGL_TILE_BOUNDS_CR = 0x8AF8;
constexpr GLenum kGL_FLOAT = 0x1406, kGL_RGBA = 0x1908, kGL_COLOR = 0x1800;
// Lists' stripped forms live this far above the program's own names.
constexpr GLuint kStrippedBase = 0x40000000u;

// The copy of a buffer object kept here is what a mapping of it points into: aligned as
// GL_MIN_MAP_BUFFER_ALIGNMENT (64 on Mesa) says a mapping's pointer minus its offset is.
template <class T>
struct MapAligned {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  MapAligned() = default;
  template <class U>
  MapAligned(const MapAligned<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlign); }
  bool operator==(const MapAligned&) const { return true; }
};
using BufferCopy = std::vector<std::byte, MapAligned<std::byte>>;

GLuint stripped_name(GLuint list) {
  return list + kStrippedBase;
}

bool is_proxy(GLenum target) {
  return target == 0x8063 || target == 0x8064 || target == 0x8070 || target == 0x851B ||
         target == 0x8C19 || target == 0x8C1B || target == 0x84F7 || target == 0x900B;
}

GLenum base_target(GLenum target) {
  return target >= kGL_CUBE_FACE_FIRST && target <= kGL_CUBE_FACE_LAST ? kGL_TEXTURE_CUBE_MAP
                                                                       : target;
}

// What a context knows that bounds, tiles and local answers need.
struct ContextState {
  bool started = false;
  MatrixState matrices;
  GLint viewport[4] = {0, 0, 0, 0};
  GLint scissor[4] = {0, 0, 0, 0};
  GLuint draw_fbo = 0, read_fbo = 0;
  // The window offset each server's raster position was last placed with: the raster
  // position lives in window coordinates, so a fresh context's (0,0) and every position set
  // before the tiling changes (a resize with follow_window, a framebuffer object bound or
  // unbound) must be moved on the servers when the offsets change. Empty until started.
  std::vector<std::array<GLint, 2>> raster_offset;
  GLenum active_texture = kGL_TEXTURE0;
  std::map<std::pair<GLenum, GLenum>, GLuint> textures;  // (unit, target) -> name
  GLuint array_buffer = 0, element_buffer = 0, vertex_array_object = 0;
  GLuint copy_read_buffer = 0, copy_write_buffer = 0;
  struct VertexArray {
    bool enabled = false;
    GLuint buffer = 0;
    GLint size = 4;
    GLenum type = kGL_FLOAT;
    GLsizei stride = 0;
    std::uintptr_t offset = 0;
  } vertex;
  GLuint program = 0;
  float point_size = 1, line_width = 1;
  // glPixelTransfer values other than the default, which apply to a texture image as it is
  // defined; uncertain once glPopAttrib or a display list may have changed them unseen.
  std::map<GLenum, GLfloat> pixel_transfer;
  bool pixel_transfer_uncertain = false;
  bool bbox_set = false;
  Box bbox;
  // Enables and current values answered here; only in a context that has the fixed-function
  // state (not a core profile).
  KnownState known;
  bool compat = true;
  bool es = false;  // an OpenGL ES context: its strings are ES's
  GLuint list_base = 0;
  bool list_base_known = true;
  // An error already taken from server 0 (around a gathered copy), for the next glGetError.
  GLenum pending_error = 0;
  // What glPushAttrib saved of the state above, for glPopAttrib to restore here too.
  struct Saved {
    GLbitfield mask;
    GLint viewport[4], scissor[4];
    GLenum matrix_mode, active_texture;
    std::map<std::pair<GLenum, GLenum>, GLuint> textures;
    KnownState known;
    GLuint list_base;
    bool list_base_known;
    std::vector<std::array<GLint, 2>> raster_offset;
  };
  std::vector<Saved> attrib_stack;
  // A push beyond the depth every GL has may have overflowed on the servers (and then their
  // stack no longer matches this one) until the stack is empty again.
  bool attrib_uncertain = false;
  // Set by lists that ran unknown lists: the texture bindings above may be wrong from then on.
  bool textures_uncertain = false;
  struct SavedClient {
    GLbitfield mask;
    KnownState known;
    VertexArray vertex;
  };
  std::vector<SavedClient> client_stack;
  bool client_uncertain = false;
};

class OneServerSink : public packer::Sink {
 public:
  explicit OneServerSink(Router* r) : router_(r) {}
  void send_commands(std::span<const std::span<const std::byte>> parts) override {
    for (auto p : parts) router_->append(server, p, traffic);
  }
  int server = 0;
  Traffic traffic = Traffic::kState;

 private:
  Router* router_;
};

// What the contexts of one share group share (GLX's shareList): object names, and the
// retained objects with what each server has of them. Contexts that share nothing count names
// from 1 each, as GL does, and programs count on it.
struct ShareGroup {
  explicit ShareGroup(std::size_t servers)
      : tex_have_(servers),
        buf_have_(servers),
        list_have_(servers),
        stripped_have_(servers),
        list_rects_key_(servers),
        stripped_rects_key_(servers) {}
  pack::NameCounters names;
  std::map<GLuint, Retained> textures_, buffers_;
  // The internal formats of the kept-back textures' levels, to raise their format errors.
  LevelFormats levels_;
  // A list was compiled with a texture definition: calling lists changes levels unseen.
  bool lists_define_images_ = false;
  std::map<GLuint, BufferCopy> buffer_data_;
  std::vector<std::map<GLuint, std::uint64_t>> tex_have_, buf_have_;
  std::set<GLuint> attached_;  // textures a framebuffer object uses (attach_texture)
  std::map<GLuint, ListRecord> lists_;
  std::vector<std::map<GLuint, std::uint64_t>> list_have_, stripped_have_;
  // For lists with window rectangles: the window_rects_key() they were sent with.
  std::vector<std::map<GLuint, std::uint64_t>> list_rects_key_, stripped_rects_key_;
  // Fragment shaders rewritten for gl_FragCoord (frag_coord.h), and the programs linked with
  // them: where their offset uniform is.
  std::map<GLuint, GLenum> shader_types_;
  std::map<GLuint, std::string> frag_coord_shaders_;  // what the program gave, to give back
  std::map<GLuint, std::set<GLuint>> program_shaders_;
  std::map<GLuint, GLint> frag_coord_programs_;
};

struct Options {
  std::string bucket, swap, stats_file;
  int frames_ahead = 1;
  bool show = false;
  int show_fps = 0;
};

class TilesortSpu : public Spu,
                    public pack::PackTarget,
                    public pack::GlxFrontend,
                    public SyncRouting,
                    public ForgetWrapper::Target,
                    public ThreadTurns::Target {
 public:
  TilesortSpu(Layout layout, std::vector<ServerLink> links, std::vector<net::ServerInfo> infos,
              Options options)
      : layout_(std::move(layout)),
        links_(std::move(links)),
        infos_(std::move(infos)),
        options_(std::move(options)),
        router_(&links_),
        packer_(router_),
        one_sink_(&router_),
        one_(one_sink_),
        replies_(links_.size()),
        no_group_(std::make_shared<ShareGroup>(links_.size())),
        g_(no_group_.get()),
        pending_finish_(links_.size()),
        show_(options_.show, options_.show_fps) {
    PackTarget::packer_ = &packer_;
    names_.counters = &g_->names;
    grid_ = options_.bucket == "uniform_grid";
    broadcast_ = options_.bucket == "broadcast";
    pipelined_ = options_.swap == "pipelined";
    merge_info();
    refuser_.raise_gl_errors();
    refuser_.fill(table);
    pack::install_generated(table, this);
    pack::install_client_side(table, this, &names_, &refuser_);
    pack::install_pixel_commands(table, this, &pixels_);
    arrays_.report_errors_to(&refuser_);
    arrays_.install(table, &table, &packer_);
    install_glx(table);
    refuser_.alias_refused(table);
    sync_.wrap(table, this);
    // Feedback and selection are read from server 0, whose feedback coordinates are its
    // tile's: moved back to the program's window here.
    render_mode_.install(
        table, &table, [this] { return current_ctx_; },
        [this](GLenum type, GLfloat* v, GLsizei n) { feedback_to_window(type, v, n); });
    next_ = table;
    install_strings();
    install_state();
    install_geometry();
    install_objects();
    install_shaders();
    install_pixels();
    install_frames();
    wrap_pixmap_flushes(table);
    // Last: what the slots above do stays, and the state is forgotten after them.
    forgets_.wrap(table, this);
    install_known();
    below_guard_ = table;
    arrays_.output_to(&below_guard_);
    begin_end_.install(table, &refuser_);
    // Outermost: a persistent mapping's writes go out before the command that uses them is
    // routed.
    pack::install_persistent_flush(table, &names_);
    // Around everything: the program's threads take turns at this one encoder.
    turns_.wrap(table, this);
  }
  ~TilesortSpu() override { shutdown(); }

  void shutdown() override {
    if (done_) return;
    done_ = true;
    packer_.flush();
    router_.flush_all();
    for (ServerLink& l : links_) {
      if (!l.conn) continue;
      (void)l.conn->send(net::MessageType::kBye, std::span<const std::byte>());
      l.conn->close_gracefully();
    }
    write_stats();
  }

  // One entry per tile's connection, for a perf SPU in front of this one.
  void connections(std::vector<ConnectionCounters>* out) const override {
    for (const ServerLink& l : links_) {
      if (!l.conn) continue;
      net::ConnectionStats s = l.conn->stats();
      out->push_back({l.conn->peer(), s.messages_sent, s.messages_received, s.bytes_sent_raw,
                      s.bytes_sent_wire, s.bytes_received_raw, s.bytes_received_wire});
    }
  }

  // PackTarget
  std::uint64_t next_request_id() override { return ++request_id_; }
  ReplyReader round_trip(std::uint64_t id, const char* command) override {
    packer_.flush();
    if (sync_all_) {
      // Every server was asked; all must answer, and the first one's answer is returned.
      router_.flush_all();
      for (std::size_t s = 1; s < links_.size(); ++s) {
        std::span<const std::byte> ignored;
        wait(int(s), id, command, &ignored);
      }
      std::span<const std::byte> payload;
      if (!wait(0, id, command, &payload)) return ReplyReader::none(command);
      return ReplyReader(payload, command);
    }
    router_.flush(sync_server_);
    std::span<const std::byte> payload;
    if (!wait(sync_server_, id, command, &payload)) return ReplyReader::none(command);
    return ReplyReader(payload, command);
  }

  // SyncRouting
  void before_sync(std::size_t slot) override {
    const char* name = kCommands[slot].name;
    bool query =
        std::strncmp(name, "glGet", 5) == 0 || std::strncmp(name, "glIs", 4) == 0 ||
        std::strcmp(name, "glReadPixels") == 0 || std::strcmp(name, "glAreTexturesResident") == 0 ||
        std::strcmp(name, "glCheckFramebufferStatus") == 0 ||
        std::strcmp(name, "crGetRenderModeData") == 0 || std::strcmp(name, "crGetUniformData") == 0;
    flush_state();
    // Sync commands nest (a mapping asks for the buffer's size): each restores the routing
    // of the one around it.
    sync_stack_.push_back({sync_all_, sync_server_, router_.recording_target()});
    router_.record_into(nullptr);
    if (query) {
      // Queries of textures and buffers are answered by server 0, which must have them.
      if (std::strstr(name, "Tex") || std::strstr(name, "Buffer") || std::strstr(name, "Image"))
        ensure_bound_objects(0);
      sync_all_ = false;
      sync_server_ = 0;
      router_.to_one(0, Traffic::kState);
    } else {
      sync_all_ = true;
      router_.to_all(Traffic::kState);
    }
  }
  void after_sync(std::size_t) override {
    packer_.flush();
    SyncScope outer = sync_stack_.back();
    sync_stack_.pop_back();
    sync_all_ = outer.all;
    sync_server_ = outer.server;
    if (sync_stack_.empty() || sync_all_)
      router_.to_all(Traffic::kState);
    else
      router_.to_one(sync_server_, Traffic::kState);
    router_.record_into(outer.record);
  }

 private:
  static TilesortSpu* self(void* s) { return static_cast<TilesortSpu*>(s); }
  ContextState& cs() { return *cur_; }

  bool wait(int s, std::uint64_t id, const char* command, std::span<const std::byte>* payload) {
    ServerLink& l = links_[std::size_t(s)];
    if (!l.conn || l.broken) return false;
    std::string error;
    auto expected = [](void* ctx, std::uint64_t got) {
      auto* pending = static_cast<std::vector<std::uint64_t>*>(ctx);
      for (auto it = pending->begin(); it != pending->end(); ++it) {
        if (*it == got) {
          pending->erase(it);
          return true;
        }
      }
      return false;
    };
    if (!pack::wait_for_reply(*l.conn, id, &replies_[std::size_t(s)], payload, &error, expected,
                              &pending_finish_[std::size_t(s)])) {
      std::string why = std::string("tilesort: ") + command + ": no reply from server " +
                        std::to_string(s) + " (" + l.address + "): " + error;
      log_error(why);
      l.broken = true;
      if (host_) host_->stream_lost(why);
      return false;
    }
    return true;
  }

  // Everything encoded so far is state: it goes to every server (or into the record being
  // made).
  void flush_state() {
    if (!packer_.empty()) {
      router_.to_all(Traffic::kState);
      packer_.flush();
    }
  }

  template <class F>
  void emit_to(int s, Traffic t, F&& f) {
    one_sink_.server = s;
    one_sink_.traffic = t;
    f(one_);
    one_.flush();
  }

  // ---- strings and limits: the intersection over the servers ----
  void merge_info() {
    info_ = infos_.empty() ? net::ServerInfo{} : infos_[0];
    extensions_ = common_extensions(&net::ServerInfo::extensions);
    info_.extensions = join(extensions_, " ");
    // A core context's list, when every server's core contexts answer otherwise; ES
    // contexts, when every server makes them.
    core_extensions_ =
        merge_kind(&net::ServerInfo::core_version, &net::ServerInfo::core_extensions);
    es_extensions_ = merge_kind(&net::ServerInfo::es_version, &net::ServerInfo::es_extensions);
    program_uniform_ = std::find(extensions_.begin(), extensions_.end(),
                                 "GL_ARB_separate_shader_objects") != extensions_.end();
  }
  // The extensions of a kind of context (core, ES) every server names, when every server
  // gave that kind's `version`; otherwise none, and the merged version is cleared (the kind
  // then answers as compatibility contexts do, or is not offered).
  std::vector<std::string> merge_kind(std::string net::ServerInfo::*version,
                                      std::string net::ServerInfo::*list) {
    bool all = !infos_.empty();
    for (const net::ServerInfo& i : infos_) all = all && !(i.*version).empty();
    if (!all) {
      (info_.*version).clear();
      return {};
    }
    std::vector<std::string> common = common_extensions(list);
    info_.*list = join(common, " ");
    return common;
  }
  // The extensions every server names in `list`, in the first server's order.
  std::vector<std::string> common_extensions(std::string net::ServerInfo::*list) const {
    if (infos_.empty()) return {};
    std::vector<std::string> common = split(infos_[0].*list, ' ');
    for (std::size_t s = 1; s < infos_.size(); ++s) {
      std::vector<std::string> theirs = split(infos_[s].*list, ' ');
      std::erase_if(common, [&](const std::string& e) {
        return std::find(theirs.begin(), theirs.end(), e) == theirs.end();
      });
    }
    return common;
  }
  void install_strings() {
    table.glGetString = {[](void* s, GLenum name) -> const GLubyte* {
                           const std::string* v = pack::server_string(
                               self(s)->info_, name, self(s)->names_.core, self(s)->cur_->es);
                           return v ? reinterpret_cast<const GLubyte*>(v->c_str()) : nullptr;
                         },
                         this};
    table.glGetStringi = {[](void* s, GLenum name, GLuint i) -> const GLubyte* {
                            bool core =
                                self(s)->names_.core && !self(s)->info_.core_version.empty();
                            auto& ext = self(s)->cur_->es ? self(s)->es_extensions_
                                        : core            ? self(s)->core_extensions_
                                                          : self(s)->extensions_;
                            if (name != 0x1F03 || i >= ext.size()) return nullptr;
                            return reinterpret_cast<const GLubyte*>(ext[i].c_str());
                          },
                          this};
    table.glGetChromiumParametervCR = {
        [](void* s, GLenum target, GLuint index, GLenum type, GLsizei count, void* values) {
          self(s)->chromium_query(target, index, type, count, values);
        },
        this};
  }

  void chromium_query(GLenum target, GLuint index, GLenum, GLsizei count, void* values) {
    std::vector<GLint> v;
    const auto& tiles = layout_.tiles();
    if (target == kGL_MURAL_SIZE_CR) v = {layout_.mural_width(), layout_.mural_height()};
    if (target == kGL_NUM_SERVERS_CR) v = {GLint(server_count_)};
    if (target == kGL_NUM_TILES_CR) v = {GLint(tiles.size())};
    if (target == kGL_TILE_BOUNDS_CR && index < tiles.size()) {
      const Tile& t = tiles[index];
      v = {t.server, t.x, t.y, t.width, t.height};
    }
    if (v.empty() || !values) return;
    std::memcpy(values, v.data(),
                sizeof(GLint) * std::min<std::size_t>(v.size(), std::size_t(count)));
  }

  // ---- viewport, scissor and raster position: offset per tile ----
  double scale_x() const { return app_w_ > 0 ? double(layout_.mural_width()) / app_w_ : 1; }
  double scale_y() const { return app_h_ > 0 ? double(layout_.mural_height()) / app_h_ : 1; }

  // A window rectangle of the program as the rectangle of tile `s`'s server window.
  void to_tile(int s, const GLint in[4], GLint out[4]) const {
    if (cur_->draw_fbo) {
      std::memcpy(out, in, sizeof(GLint) * 4);
      return;
    }
    const Tile& t = layout_.tiles()[std::size_t(s)];
    double sx = scale_x(), sy = scale_y();
    out[0] = GLint(std::lround(in[0] * sx)) - t.gl.x;
    out[1] = GLint(std::lround(in[1] * sy)) - t.gl.y;
    out[2] = GLint(std::lround(in[2] * sx));
    out[3] = GLint(std::lround(in[3] * sy));
  }

  void emit_viewports() {
    if (recording_) return;
    flush_state();
    for (std::size_t s = 0; s < links_.size(); ++s) {
      GLint v[4], sc[4];
      to_tile(int(s), cur_->viewport, v);
      to_tile(int(s), cur_->scissor, sc);
      emit_to(int(s), Traffic::kState, [&](packer::Packer& p) {
        packer::pack_glViewport(p, v[0], v[1], v[2], v[3]);
        packer::pack_glScissor(p, sc[0], sc[1], sc[2], sc[3]);
      });
    }
    emit_frag_coord_offsets();
  }

  // Where each server's raster position should be placed now: at its tile's offset, or at
  // none while a framebuffer object is bound.
  std::array<GLint, 2> raster_offset_wanted(std::size_t s) const {
    const Tile& t = layout_.tiles()[s];
    return {cur_->draw_fbo ? 0 : t.gl.x, cur_->draw_fbo ? 0 : t.gl.y};
  }

  // A position just set through the viewport or by glWindowPos is where it should be.
  void raster_placed_now() {
    if (!cur_->started) return;
    cur_->raster_offset.resize(links_.size());
    for (std::size_t s = 0; s < links_.size(); ++s)
      cur_->raster_offset[s] = raster_offset_wanted(s);
  }

  // Before a command that draws at the raster position (or a list that may): moves each
  // server's position by the change of its tile's offset since it was placed, with the
  // zero-sized glBitmap that moves it without drawing or touching the raster colour (an
  // invalid position stays invalid, as on one display). Done here rather than when the tiling
  // changes, because binding a framebuffer object that is not yet complete would make the
  // move an error. Scaling is not followed: pixel rectangles and bitmaps are not scaled on a
  // scaled mural either.
  void place_raster_positions() {
    if (recording_ || !cur_->started) return;
    std::vector<std::array<GLint, 2>>& placed = cur_->raster_offset;
    placed.resize(links_.size(), std::array<GLint, 2>{0, 0});
    for (std::size_t s = 0; s < links_.size(); ++s) {
      std::array<GLint, 2> want = raster_offset_wanted(s);
      if (want == placed[s]) continue;
      flush_state();  // after what the program sent before
      GLfloat dx = GLfloat(placed[s][0] - want[0]), dy = GLfloat(placed[s][1] - want[1]);
      emit_to(int(s), Traffic::kState, [&](packer::Packer& p) {
        pixels::pack_glBitmap(p, pixels::Source{}, 0, 0, 0, 0, dx, dy);
      });
      placed[s] = want;
    }
  }

  void window_rect(bool scissor, GLint x, GLint y, GLsizei w, GLsizei h) {
    if (recording_) {
      // Into the list as the program gave it; ensure_list offsets it for each server. The
      // state changes when the list runs (list_bounds), not now.
      ListItem item{scissor ? ListItem::kScissor : ListItem::kViewport, {}, {}, 0};
      GLint r[4] = {x, y, w, h};
      std::memcpy(item.rect, r, sizeof r);
      cur_list_->items.push_back(item);
      cur_list_->window_rects = true;
      if (scissor)
        packer::pack_glScissor(packer_, x, y, w, h);
      else
        packer::pack_glViewport(packer_, x, y, w, h);
      return;
    }
    GLint v[4] = {x, y, w, h};
    std::memcpy(scissor ? cs().scissor : cs().viewport, v, sizeof v);
    emit_viewports();
  }

  // What a list's rewritten glViewport/glScissor depend on: a list sent with another key is
  // sent again.
  std::uint64_t window_rects_key() const {
    return (cur_->draw_fbo ? 1u : 0u) | std::uint64_t(std::uint32_t(app_w_) & 0xFFFFFFu) << 1 |
           std::uint64_t(std::uint32_t(app_h_) & 0xFFFFFFu) << 25;
  }

  // `body` with every glViewport and glScissor put in server `s`'s window coordinates.
  std::vector<std::byte> rects_for_server(int s, const std::vector<std::byte>& body) const {
    static const std::uint32_t viewport = kCommands[find_command("glViewport")].opcode,
                               scissor = kCommands[find_command("glScissor")].opcode;
    std::vector<std::byte> out = body;
    std::size_t at = 0;
    while (at + 8 <= out.size()) {
      std::uint32_t opcode, len;
      std::memcpy(&opcode, out.data() + at, 4);
      std::memcpy(&len, out.data() + at + 4, 4);
      if (len < 8 || at + len > out.size()) break;  // our own encoding: cannot happen
      if ((opcode == viewport || opcode == scissor) && len >= 8 + 16) {
        GLint in[4], tiled[4];
        std::memcpy(in, out.data() + at + 8, sizeof in);
        to_tile(s, in, tiled);
        std::memcpy(out.data() + at + 8, tiled, sizeof tiled);
      }
      at += len;
    }
    return out;
  }

  void window_pos(double x, double y, double z) {
    flush_state();
    if (recording_) {
      packer::pack_glWindowPos3f(packer_, GLfloat(x), GLfloat(y), GLfloat(z));
      state_op({StateOp::kRasterPlaced});
      return;
    }
    for (std::size_t s = 0; s < links_.size(); ++s) {
      const Tile& t = layout_.tiles()[s];
      double ox = cur_->draw_fbo ? 0 : t.gl.x, oy = cur_->draw_fbo ? 0 : t.gl.y;
      double sx = cur_->draw_fbo ? 1 : scale_x(), sy = cur_->draw_fbo ? 1 : scale_y();
      emit_to(int(s), Traffic::kState, [&](packer::Packer& p) {
        packer::pack_glWindowPos3f(p, GLfloat(x * sx - ox), GLfloat(y * sy - oy), GLfloat(z));
      });
    }
    raster_placed_now();
  }

  // GL's minimum depth of both attribute stacks, and Mesa's.
  static constexpr std::size_t kAttribDepth = 16;

  void push_attrib(GLbitfield mask) {
    ContextState& c = cs();
    if (c.attrib_stack.size() >= kAttribDepth) c.attrib_uncertain = true;
    ContextState::Saved sv{mask,       {},      {},          c.matrices.gl_mode(), c.active_texture,
                           c.textures, c.known, c.list_base, c.list_base_known,    c.raster_offset};
    std::memcpy(sv.viewport, c.viewport, sizeof sv.viewport);
    std::memcpy(sv.scissor, c.scissor, sizeof sv.scissor);
    c.attrib_stack.push_back(std::move(sv));
  }
  void pop_attrib() {
    ContextState& c = cs();
    if (c.attrib_stack.empty()) return;  // GL's stack underflow: the server reports it
    ContextState::Saved sv = std::move(c.attrib_stack.back());
    c.attrib_stack.pop_back();
    constexpr GLbitfield kCurrent = 0x1, kViewport = 0x800, kTransform = 0x1000, kTexture = 0x40000,
                         kScissor = 0x80000, kList = 0x20000;
    // The servers restore their own (offset) viewport and scissor; these are the program's.
    if (sv.mask & kViewport) std::memcpy(c.viewport, sv.viewport, sizeof sv.viewport);
    if (sv.mask & kScissor) std::memcpy(c.scissor, sv.scissor, sizeof sv.scissor);
    if (sv.mask & kTransform) c.matrices.mode(sv.matrix_mode);
    // The servers' raster positions come back where they were placed at the push.
    if ((sv.mask & kCurrent) && !c.attrib_uncertain) c.raster_offset = std::move(sv.raster_offset);
    if (sv.mask & kTexture) {
      c.active_texture = sv.active_texture;
      c.textures = std::move(sv.textures);
    }
    if (c.attrib_uncertain) {
      // Which entry the servers popped is not known: nothing they restore is.
      c.known.forget_enables();
      c.known.forget_current();
      c.list_base_known = false;
    } else {
      c.known.restore(sv.known, sv.mask);
      if (sv.mask & kList) {
        c.list_base = sv.list_base;
        c.list_base_known = sv.list_base_known;
      }
    }
    if (c.attrib_stack.empty()) c.attrib_uncertain = false;
  }

  // glClientAttribDefaultEXT: GL's initial arrays of the bound vertex array object (the
  // enables followed here are the default object's), client active texture and array buffer
  // binding, as Mesa resets them.
  void client_defaults(GLbitfield mask) {
    ContextState& c = cs();
    if (!(mask & 0x2)) return;  // GL_CLIENT_VERTEX_ARRAY_BIT
    if (!c.vertex_array_object) {
      c.known.restore_client(KnownState{}, mask);
      c.element_buffer = 0;
    }
    c.known.set_client_active(0);
    c.vertex = ContextState::VertexArray{};
    c.array_buffer = 0;
  }

  void push_client_attrib(GLbitfield mask) {
    ContextState& c = cs();
    if (c.client_stack.size() >= kAttribDepth) c.client_uncertain = true;
    c.client_stack.push_back({mask, c.known, c.vertex});
  }
  void pop_client_attrib() {
    ContextState& c = cs();
    if (c.client_stack.empty()) return;
    ContextState::SavedClient sv = std::move(c.client_stack.back());
    c.client_stack.pop_back();
    constexpr GLbitfield kClientVertexArray = 0x2;
    if (c.client_uncertain) {
      c.known.forget_client();
    } else if (sv.mask & kClientVertexArray) {
      c.known.restore_client(sv.known, sv.mask);
      c.vertex = sv.vertex;
    }
    if (c.client_stack.empty()) c.client_uncertain = false;
  }

  // State the program set that this SPU follows: answered without a round trip.
  bool local_query(GLenum pname, GLint* out) {
    const ContextState& c = *cur_;
    auto one = [&](GLint v) {
      out[0] = v;
      return true;
    };
    switch (pname) {
      case 0x0BA0:  // GL_MATRIX_MODE
        if (!c.matrices.mode_known()) return false;
        return one(GLint(c.matrices.gl_mode()));
      case 0x84E0:  // GL_ACTIVE_TEXTURE
      case 0x8069:  // GL_TEXTURE_BINDING_2D
      case 0x8068:  // GL_TEXTURE_BINDING_1D
      case 0x806A:  // GL_TEXTURE_BINDING_3D
      case 0x8514:  // GL_TEXTURE_BINDING_CUBE_MAP
        if (c.textures_uncertain) return false;
        break;
    }
    switch (pname) {
      case 0x84E0:  // GL_ACTIVE_TEXTURE
        return one(GLint(c.active_texture));
      case 0x8069:  // GL_TEXTURE_BINDING_2D
        return one(GLint(bound_texture(0x0DE1)));
      case 0x8068:  // GL_TEXTURE_BINDING_1D
        return one(GLint(bound_texture(0x0DE0)));
      case 0x806A:  // GL_TEXTURE_BINDING_3D
        return one(GLint(bound_texture(0x806F)));
      case 0x8514:  // GL_TEXTURE_BINDING_CUBE_MAP
        return one(GLint(bound_texture(kGL_TEXTURE_CUBE_MAP)));
      case 0x8894:  // GL_ARRAY_BUFFER_BINDING
        return one(GLint(c.array_buffer));
      case 0x8895:  // GL_ELEMENT_ARRAY_BUFFER_BINDING (vertex array objects keep their own)
        if (c.vertex_array_object) return false;
        return one(GLint(c.element_buffer));
      case 0x8B8D:  // GL_CURRENT_PROGRAM
        return one(GLint(c.program));
      case 0x8CA6:  // GL_DRAW_FRAMEBUFFER_BINDING
        return one(GLint(c.draw_fbo));
      case 0x8CAA:  // GL_READ_FRAMEBUFFER_BINDING
        return one(GLint(c.read_fbo));
    }
    return local_query4(pname, out);
  }

  bool local_matrix(GLenum pname, double* out) {
    if (pname != 0x0BA6 && pname != 0x0BA7) return false;  // GL_MODELVIEW/PROJECTION_MATRIX
    if (!cur_->matrices.known(pname == 0x0BA6 ? MatrixState::kModelview : MatrixState::kProjection))
      return false;
    const Mat4& m = pname == 0x0BA6 ? cur_->matrices.modelview() : cur_->matrices.projection();
    for (int i = 0; i < 16; ++i) out[i] = m[std::size_t(i)];
    return true;
  }

  bool local_query4(GLenum pname, GLint* out) {
    if (pname == kGL_VIEWPORT) {
      std::memcpy(out, cur_->viewport, sizeof(GLint) * 4);
      return true;
    }
    if (pname == kGL_SCISSOR_BOX) {
      std::memcpy(out, cur_->scissor, sizeof(GLint) * 4);
      return true;
    }
    return false;
  }

  static int local_count(GLenum pname) {
    return pname == kGL_VIEWPORT || pname == kGL_SCISSOR_BOX ? 4 : 1;
  }

  // ---- enables, current values and the list base, answered here when known ----
  struct Answer {
    int n = 1;
    // Current values are GL floats: glGetFloatv and glGetDoublev are answered here, while
    // glGetIntegerv and glGetBooleanv are asked (GL's conversions of them are not repeated).
    bool floats = false;
    GLint i[4] = {};
    GLfloat f[4] = {};
  };

  static unsigned unit_of(GLenum texture) { return texture - kGL_TEXTURE0; }

  // A limit of server 0, asked once (a round trip the first time).
  GLint limit(GLenum pname) {
    auto it = limits_.find(pname);
    if (it != limits_.end()) return it->second;
    GLint v[4] = {0, 0, 0, 0};
    next_.glGetIntegerv(pname, v);
    limits_[pname] = v[0];
    return v[0];
  }
  // Units 0 and 1 exist everywhere (GL 1.3); a higher unit only below the server's limit,
  // else GL reports an error for it, which only the server can.
  bool unit_answerable(unsigned unit, GLenum max_pname) {
    if (unit < 2) return true;
    return unit < unsigned(KnownState::kUnits) && GLint(unit) < limit(max_pname);
  }
  bool answerable() const { return cur_->started && cur_->compat && !in_begin_; }

  bool local_cap(GLenum cap, GLint* out) {
    if (!answerable()) return false;
    const ContextState& c = *cur_;
    std::optional<bool> v;
    if (KnownState::followed(cap)) {
      unsigned unit = unit_of(c.active_texture);
      if (KnownState::per_unit(cap) && !unit_answerable(unit, kGL_MAX_TEXTURE_UNITS)) return false;
      v = c.known.enabled(cap, unit);
    } else if (KnownState::client_cap(cap)) {
      if (c.vertex_array_object) return false;
      if (cap == kGL_TEXTURE_COORD_ARRAY &&
          !unit_answerable(c.known.client_active(), kGL_MAX_TEXTURE_COORDS))
        return false;
      v = c.known.client_enabled(cap);
    }
    if (!v) return false;
    *out = *v ? 1 : 0;
    return true;
  }

  bool local_answer(GLenum pname, Answer* a) {
    if (local_query(pname, a->i)) {
      a->n = local_count(pname);
      return true;
    }
    if (local_cap(pname, a->i)) return true;
    if (!answerable()) return false;
    const ContextState& c = *cur_;
    switch (pname) {
      case 0x84E1:  // GL_CLIENT_ACTIVE_TEXTURE
        a->i[0] = GLint(kGL_TEXTURE0 + c.known.client_active());
        return true;
      case 0x0B32:  // GL_LIST_BASE
        if (!c.list_base_known) return false;
        a->i[0] = GLint(c.list_base);
        return true;
      case 0x0B03:  // GL_CURRENT_TEXTURE_COORDS
        if (!unit_answerable(unit_of(c.active_texture), kGL_MAX_TEXTURE_COORDS)) return false;
        break;
    }
    if (!c.known.current(pname, unit_of(c.active_texture), a->f, &a->n)) return false;
    a->floats = true;
    return true;
  }

  // ForgetWrapper::Target: a command whose effect on the followed state is not decoded.
  void forget(StateOp::Kind what) override {
    // Client state changes at once, even while a list is compiled.
    if (what == StateOp::kForgetEnables) cs().known.forget_client();
    state_op(StateOp{what});
  }

  // A change of the state followed here: into the list being compiled, else applied now.
  void state_op(const StateOp& op) {
    if (recording_) {
      cur_list_->items.push_back(
          ListItem{ListItem::kState, Box{}, {}, unsigned(cur_list_->ops.size())});
      cur_list_->ops.push_back(op);
      return;
    }
    apply_state(op);
  }

  void apply_state(const StateOp& op) {
    ContextState& c = cs();
    switch (op.kind) {
      case StateOp::kEnable:
        c.known.enable(op.a, op.b != 0, unit_of(c.active_texture));
        break;
      case StateOp::kForgetCap:
        c.known.forget_cap(op.a);
        break;
      case StateOp::kForgetEnables:
        c.known.forget_enables();
        break;
      case StateOp::kForgetCurrent:
        c.known.forget_current();
        break;
      case StateOp::kForgetTexCoord:
        c.known.forget_texcoords();
        break;
      case StateOp::kActiveTexture:
        c.active_texture = op.a;
        break;
      case StateOp::kBindTexture:
        c.textures[{c.active_texture, op.a}] = op.b;
        break;
      case StateOp::kPushAttrib:
        push_attrib(op.a);
        break;
      case StateOp::kPopAttrib:
        pop_attrib();
        break;
      case StateOp::kColor:
        c.known.set_color(op.v);
        break;
      case StateOp::kNormal:
        c.known.set_normal(op.v);
        break;
      case StateOp::kTexCoord:
        c.known.set_texcoord(op.a, op.v);
        break;
      case StateOp::kListBase:
        c.list_base = op.a;
        c.list_base_known = true;
        break;
      case StateOp::kForgetAll:
        c.known.forget_enables();
        c.known.forget_current();
        c.list_base_known = false;
        break;
      case StateOp::kRasterPlaced:
        raster_placed_now();
        break;
    }
  }

  // After lists that cannot be known here ran: what they may have changed of the state
  // followed here is no longer known (queries go to server 0, draws to every server, and
  // textures are sent everywhere with every change).
  void forget_what_lists_change() {
    apply_state({StateOp::kForgetAll});
    cur_->matrices.forget();
    cur_->textures_uncertain = true;
  }

  void set_cap(GLenum cap, bool on) {
    // Inside glBegin/glEnd it is an error, and changes nothing.
    if (in_begin_ || !KnownState::followed(cap)) return;
    state_op({StateOp::kEnable, cap, on ? 1u : 0u});
  }

  template <class T>
  static GLfloat color_float(T v) {
    // As Mesa converts (UBYTE_TO_FLOAT): the other integer types are not decoded here.
    if constexpr (std::is_same_v<T, GLubyte>)
      return GLfloat(v) / 255.0f;
    else
      return GLfloat(v);
  }
  template <class T>
  void color(int n, const T* p) {
    StateOp op{StateOp::kColor};
    for (int k = 0; k < n; ++k) op.v[k] = color_float(p[k]);
    if (n == 3) op.v[3] = 1;
    state_op(op);
  }
  template <class T>
  void normal(const T* p) {
    StateOp op{StateOp::kNormal};
    for (int k = 0; k < 3; ++k) op.v[k] = GLfloat(p[k]);
    state_op(op);
  }
  // glTexCoord (unit GL_TEXTURE0) and glMultiTexCoord: missing components are 0, 0, 1.
  template <class T>
  void texcoord(GLenum unit, int n, const T* p) {
    StateOp op{StateOp::kTexCoord, unit_of(unit)};
    op.v[0] = op.v[1] = op.v[2] = 0;
    op.v[3] = 1;
    for (int k = 0; k < n; ++k) op.v[k] = GLfloat(p[k]);
    // Mesa takes a unit beyond its eight modulo eight: which one changes is not decided here.
    if (op.a >= unsigned(KnownState::kUnits)) op = StateOp{StateOp::kForgetTexCoord};
    state_op(op);
  }

  void client_active_texture(GLenum unit) {
    unsigned u = unit_of(unit);
    // A unit beyond the server's limit is an error there and changes nothing.
    if (u < 2 || GLint(u) < limit(kGL_MAX_TEXTURE_COORDS)) cs().known.set_client_active(u);
    next_.glClientActiveTexture(unit);
  }

  // The lists glCallLists runs, decoded as GL does; false when they cannot be known here.
  bool decode_lists(GLsizei n, GLenum type, const void* lists, std::vector<GLuint>* out) const {
    if (!cur_->list_base_known || !decode_list_offsets(n, type, lists, out)) return false;
    for (GLuint& l : *out) l += cur_->list_base;
    return true;
  }

  // The same before glListBase's base is added (which is the one in force when it runs).
  static bool decode_list_offsets(GLsizei n, GLenum type, const void* lists,
                                  std::vector<GLuint>* out) {
    if (n < 0 || (n > 0 && !lists)) return false;
    const auto* b = static_cast<const unsigned char*>(lists);
    for (GLsizei i = 0; i < n; ++i) {
      std::size_t k = std::size_t(i);
      GLuint v = 0;
      switch (type) {
        case 0x1400:  // GL_BYTE
          v = GLuint(GLint(static_cast<signed char>(b[k])));
          break;
        case 0x1401:  // GL_UNSIGNED_BYTE
          v = b[k];
          break;
        case 0x1402: {  // GL_SHORT
          GLshort x;
          std::memcpy(&x, b + 2 * k, 2);
          v = GLuint(GLint(x));
          break;
        }
        case 0x1403: {  // GL_UNSIGNED_SHORT
          GLushort x;
          std::memcpy(&x, b + 2 * k, 2);
          v = x;
          break;
        }
        case 0x1404:  // GL_INT
        case 0x1405:  // GL_UNSIGNED_INT
          std::memcpy(&v, b + 4 * k, 4);
          break;
        case 0x1407:  // GL_2_BYTES
          v = GLuint(b[2 * k]) << 8 | b[2 * k + 1];
          break;
        case 0x1408:  // GL_3_BYTES
          v = GLuint(b[3 * k]) << 16 | GLuint(b[3 * k + 1]) << 8 | b[3 * k + 2];
          break;
        case 0x1409:  // GL_4_BYTES
          v = GLuint(b[4 * k]) << 24 | GLuint(b[4 * k + 1]) << 16 | GLuint(b[4 * k + 2]) << 8 |
              b[4 * k + 3];
          break;
        default:  // GL_FLOAT (rounding is the implementation's) and errors
          return false;
      }
      out->push_back(v);
    }
    return true;
  }

  // Instanced draws are refused while a display list is compiled (ARB_draw_instanced: the
  // error is raised then, and the list does not hold them), as Mesa does. Kept for the
  // servers, the draw would raise its error when the list reaches them, at glCallList.
  bool refused_in_list() {
    if (!recording_) return false;
    refuser_.raise(kGL_INVALID_OPERATION);
    return true;
  }

  void install_known() {
    DispatchTable& t = table;
    t.glGetError = {[](void* s) -> GLenum {
                      ContextState& c = self(s)->cs();
                      GLenum e = c.pending_error;
                      c.pending_error = 0;
                      // A call refused here is the program's error too, before the servers'.
                      if (!e) e = self(s)->refuser_.take_gl_error();
                      return e ? e : self(s)->next_.glGetError();
                    },
                    this};
    t.glEnable = {[](void* s, GLenum cap) {
                    self(s)->set_cap(cap, true);
                    self(s)->next_.glEnable(cap);
                  },
                  this};
    t.glDisable = {[](void* s, GLenum cap) {
                     self(s)->set_cap(cap, false);
                     self(s)->next_.glDisable(cap);
                   },
                   this};
    // The cap of one draw buffer or viewport: glIsEnabled answers the first one's.
    t.glEnablei = {[](void* s, GLenum cap, GLuint i) {
                     self(s)->state_op({StateOp::kForgetCap, cap});
                     self(s)->next_.glEnablei(cap, i);
                   },
                   this};
    t.glDisablei = {[](void* s, GLenum cap, GLuint i) {
                      self(s)->state_op({StateOp::kForgetCap, cap});
                      self(s)->next_.glDisablei(cap, i);
                    },
                    this};
    t.glListBase = {[](void* s, GLuint base) {
                      self(s)->state_op({StateOp::kListBase, base});
                      self(s)->next_.glListBase(base);
                    },
                    this};
    t.glPushClientAttrib = {[](void* s, GLbitfield mask) {
                              self(s)->push_client_attrib(mask);
                              self(s)->next_.glPushClientAttrib(mask);
                            },
                            this};
    t.glPopClientAttrib = {[](void* s) {
                             self(s)->pop_client_attrib();
                             self(s)->next_.glPopClientAttrib();
                           },
                           this};
    t.glPushClientAttribDefaultEXT = {[](void* s, GLbitfield mask) {
                                        self(s)->push_client_attrib(mask);
                                        self(s)->client_defaults(mask);
                                        self(s)->next_.glPushClientAttribDefaultEXT(mask);
                                      },
                                      this};
    t.glClientAttribDefaultEXT = {[](void* s, GLbitfield mask) {
                                    self(s)->client_defaults(mask);
                                    self(s)->next_.glClientAttribDefaultEXT(mask);
                                  },
                                  this};
    t.glClientActiveTexture = {[](void* s, GLenum unit) { self(s)->client_active_texture(unit); },
                               this};
    alias(t.glClientActiveTextureARB, t.glClientActiveTexture);
    // It enables and disables arrays by its format.
    t.glInterleavedArrays = {[](void* s, GLenum format, GLsizei stride, const void* p) {
                               if (!self(s)->cs().vertex_array_object)
                                 self(s)->cs().known.forget_client();
                               self(s)->next_.glInterleavedArrays(format, stride, p);
                             },
                             this};
#define TS_COLOR(n, sfx, T)                                       \
  t.glColor##n##sfx = {[](void* s, auto... a) {                   \
                         T v[] = {a...};                          \
                         self(s)->color(n, v);                    \
                         self(s)->next_.glColor##n##sfx(a...);    \
                       },                                         \
                       this};                                     \
  t.glColor##n##sfx##v = {[](void* s, const T* p) {               \
                            self(s)->color(n, p);                 \
                            self(s)->next_.glColor##n##sfx##v(p); \
                          },                                      \
                          this};
    TS_COLOR(3, f, GLfloat)
    TS_COLOR(4, f, GLfloat)
    TS_COLOR(3, d, GLdouble)
    TS_COLOR(4, d, GLdouble)
    TS_COLOR(3, ub, GLubyte)
    TS_COLOR(4, ub, GLubyte)
#undef TS_COLOR
#define TS_NORMAL(sfx, T)                                       \
  t.glNormal3##sfx = {[](void* s, T x, T y, T z) {              \
                        T v[] = {x, y, z};                      \
                        self(s)->normal(v);                     \
                        self(s)->next_.glNormal3##sfx(x, y, z); \
                      },                                        \
                      this};                                    \
  t.glNormal3##sfx##v = {[](void* s, const T* p) {              \
                           self(s)->normal(p);                  \
                           self(s)->next_.glNormal3##sfx##v(p); \
                         },                                     \
                         this};
    TS_NORMAL(f, GLfloat)
    TS_NORMAL(d, GLdouble)
#undef TS_NORMAL
#define TS_TEXCOORD(n, sfx, T)                                                          \
  t.glTexCoord##n##sfx = {[](void* s, auto... a) {                                      \
                            T v[] = {a...};                                             \
                            self(s)->texcoord(kGL_TEXTURE0, n, v);                      \
                            self(s)->next_.glTexCoord##n##sfx(a...);                    \
                          },                                                            \
                          this};                                                        \
  t.glTexCoord##n##sfx##v = {[](void* s, const T* p) {                                  \
                               self(s)->texcoord(kGL_TEXTURE0, n, p);                   \
                               self(s)->next_.glTexCoord##n##sfx##v(p);                 \
                             },                                                         \
                             this};                                                     \
  t.glMultiTexCoord##n##sfx = {[](void* s, GLenum unit, auto... a) {                    \
                                 T v[] = {a...};                                        \
                                 self(s)->texcoord(unit, n, v);                         \
                                 self(s)->next_.glMultiTexCoord##n##sfx(unit, a...);    \
                               },                                                       \
                               this};                                                   \
  t.glMultiTexCoord##n##sfx##v = {[](void* s, GLenum unit, const T* p) {                \
                                    self(s)->texcoord(unit, n, p);                      \
                                    self(s)->next_.glMultiTexCoord##n##sfx##v(unit, p); \
                                  },                                                    \
                                  this};                                                \
  alias(t.glMultiTexCoord##n##sfx##ARB, t.glMultiTexCoord##n##sfx);                     \
  alias(t.glMultiTexCoord##n##sfx##v##ARB, t.glMultiTexCoord##n##sfx##v);
#define TS_TEXCOORD_N(n)     \
  TS_TEXCOORD(n, f, GLfloat) \
  TS_TEXCOORD(n, d, GLdouble) TS_TEXCOORD(n, s, GLshort) TS_TEXCOORD(n, i, GLint)
    TS_TEXCOORD_N(1)
    TS_TEXCOORD_N(2)
    TS_TEXCOORD_N(3)
    TS_TEXCOORD_N(4)
#undef TS_TEXCOORD_N
#undef TS_TEXCOORD
  }

  void install_state() {
    DispatchTable& t = table;
    // Errors inside glBegin/glEnd: nothing is pushed or popped.
    t.glPushAttrib = {[](void* s, GLbitfield mask) {
                        if (!self(s)->in_begin_) self(s)->state_op({StateOp::kPushAttrib, mask});
                        self(s)->next_.glPushAttrib(mask);
                      },
                      this};
    t.glPopAttrib = {[](void* s) {
                       TilesortSpu* ts = self(s);
                       if (!ts->in_begin_) ts->state_op({StateOp::kPopAttrib});
                       if (ts->cur_ && !ts->cur_->pixel_transfer.empty())
                         ts->cur_->pixel_transfer_uncertain = true;
                       ts->next_.glPopAttrib();
                     },
                     this};
    t.glPixelTransferf = {[](void* s, GLenum pname, GLfloat v) {
                            self(s)->pixel_transfer(pname, v);
                            self(s)->next_.glPixelTransferf(pname, v);
                          },
                          this};
    t.glPixelTransferi = {[](void* s, GLenum pname, GLint v) {
                            self(s)->pixel_transfer(pname, static_cast<GLfloat>(v));
                            self(s)->next_.glPixelTransferi(pname, v);
                          },
                          this};
    t.glViewport = {[](void* s, GLint x, GLint y, GLsizei w, GLsizei h) {
                      self(s)->window_rect(false, x, y, w, h);
                    },
                    this};
    t.glScissor = {[](void* s, GLint x, GLint y, GLsizei w, GLsizei h) {
                     self(s)->window_rect(true, x, y, w, h);
                   },
                   this};
    t.glGetIntegerv = {[](void* s, GLenum pname, GLint* v) {
                         Answer a;
                         if (!self(s)->local_answer(pname, &a) || a.floats)
                           return self(s)->next_.glGetIntegerv(pname, v);
                         for (int k = 0; k < a.n; ++k) v[k] = a.i[k];
                       },
                       this};
    t.glGetFloatv = {[](void* s, GLenum pname, GLfloat* v) {
                       Answer a;
                       if (!self(s)->local_answer(pname, &a))
                         return self(s)->next_.glGetFloatv(pname, v);
                       for (int k = 0; k < a.n; ++k) v[k] = a.floats ? a.f[k] : GLfloat(a.i[k]);
                     },
                     this};
    t.glGetDoublev = {[](void* s, GLenum pname, GLdouble* v) {
                        Answer a;
                        if (self(s)->local_matrix(pname, v)) return;
                        if (!self(s)->local_answer(pname, &a))
                          return self(s)->next_.glGetDoublev(pname, v);
                        for (int k = 0; k < a.n; ++k) v[k] = a.floats ? a.f[k] : GLdouble(a.i[k]);
                      },
                      this};
    t.glGetBooleanv = {[](void* s, GLenum pname, GLboolean* v) {
                         Answer a;
                         if (!self(s)->local_answer(pname, &a) || a.floats)
                           return self(s)->next_.glGetBooleanv(pname, v);
                         for (int k = 0; k < a.n; ++k) v[k] = a.i[k] != 0;
                       },
                       this};
    t.glIsEnabled = {[](void* s, GLenum cap) -> GLboolean {
                       GLint v = 0;
                       if (!self(s)->local_cap(cap, &v)) return self(s)->next_.glIsEnabled(cap);
                       return v ? 1 : 0;
                     },
                     this};
#define TS_WINDOW_POS2(name, T) \
  t.name = {[](void* s, T x, T y) { self(s)->window_pos(double(x), double(y), 0); }, this};
#define TS_WINDOW_POS2V(name, T) \
  t.name = {[](void* s, const T* v) { self(s)->window_pos(double(v[0]), double(v[1]), 0); }, this};
#define TS_WINDOW_POS3(name, T)                                                                   \
  t.name = {[](void* s, T x, T y, T z) { self(s)->window_pos(double(x), double(y), double(z)); }, \
            this};
#define TS_WINDOW_POS3V(name, T)                                                                  \
  t.name = {                                                                                      \
      [](void* s, const T* v) { self(s)->window_pos(double(v[0]), double(v[1]), double(v[2])); }, \
      this};
#define TS_WINDOW_POS_ALL(suffix)                   \
  TS_WINDOW_POS2(glWindowPos2d##suffix, GLdouble)   \
  TS_WINDOW_POS2(glWindowPos2f##suffix, GLfloat)    \
  TS_WINDOW_POS2(glWindowPos2i##suffix, GLint)      \
  TS_WINDOW_POS2(glWindowPos2s##suffix, GLshort)    \
  TS_WINDOW_POS2V(glWindowPos2dv##suffix, GLdouble) \
  TS_WINDOW_POS2V(glWindowPos2fv##suffix, GLfloat)  \
  TS_WINDOW_POS2V(glWindowPos2iv##suffix, GLint)    \
  TS_WINDOW_POS2V(glWindowPos2sv##suffix, GLshort)  \
  TS_WINDOW_POS3(glWindowPos3d##suffix, GLdouble)   \
  TS_WINDOW_POS3(glWindowPos3f##suffix, GLfloat)    \
  TS_WINDOW_POS3(glWindowPos3i##suffix, GLint)      \
  TS_WINDOW_POS3(glWindowPos3s##suffix, GLshort)    \
  TS_WINDOW_POS3V(glWindowPos3dv##suffix, GLdouble) \
  TS_WINDOW_POS3V(glWindowPos3fv##suffix, GLfloat)  \
  TS_WINDOW_POS3V(glWindowPos3iv##suffix, GLint)    \
  TS_WINDOW_POS3V(glWindowPos3sv##suffix, GLshort)
    TS_WINDOW_POS_ALL()
    TS_WINDOW_POS_ALL(ARB)
#undef TS_WINDOW_POS_ALL
#undef TS_WINDOW_POS2
#undef TS_WINDOW_POS2V
#undef TS_WINDOW_POS3
#undef TS_WINDOW_POS3V
    t.glBindFramebuffer = {
        [](void* s, GLenum target, GLuint fb) { self(s)->bind_framebuffer(target, fb, false); },
        this};
    t.glBindFramebufferEXT = {
        [](void* s, GLenum target, GLuint fb) { self(s)->bind_framebuffer(target, fb, true); },
        this};
    t.glUseProgram = {[](void* s, GLuint p) {
                        if (!self(s)->recording_) self(s)->cs().program = p;
                        self(s)->next_.glUseProgram(p);
                        self(s)->emit_frag_coord_offsets(true);
                      },
                      this};
    t.glUseProgramObjectARB = {[](void* s, GLhandleARB p) {
                                 if (!self(s)->recording_) self(s)->cs().program = GLuint(p);
                                 self(s)->next_.glUseProgramObjectARB(p);
                                 self(s)->emit_frag_coord_offsets(true);
                               },
                               this};
    t.glPointSize = {[](void* s, GLfloat v) {
                       self(s)->cs().point_size = v;
                       self(s)->next_.glPointSize(v);
                     },
                     this};
    t.glLineWidth = {[](void* s, GLfloat v) {
                       self(s)->cs().line_width = v;
                       self(s)->next_.glLineWidth(v);
                     },
                     this};
    t.glChromiumParametervCR = {
        [](void* s, GLenum target, GLenum type, GLsizei count, const void* values) {
          self(s)->chromium_parameter(target, type, count, values);
        },
        this};
    install_matrices();
  }

  void bind_framebuffer(GLenum target, GLuint fb, bool ext) {
    ContextState& c = cs();
    bool was = c.draw_fbo != 0;
    if (target == kGL_FRAMEBUFFER || target == kGL_DRAW_FRAMEBUFFER) c.draw_fbo = fb;
    if (target == kGL_FRAMEBUFFER || target == kGL_READ_FRAMEBUFFER) c.read_fbo = fb;
    if (ext)
      next_.glBindFramebufferEXT(target, fb);
    else
      next_.glBindFramebuffer(target, fb);
    // Into a framebuffer object nothing is tiled: every server renders it whole.
    if (was != (c.draw_fbo != 0)) emit_viewports();
  }

  void chromium_parameter(GLenum target, GLenum type, GLsizei count, const void* values) {
    ContextState& c = cs();
    if (target == kGL_OBJECT_BBOX_CR && type == kGL_FLOAT && count >= 6 && values) {
      const GLfloat* v = static_cast<const GLfloat*>(values);
      c.bbox = Box{};
      c.bbox.add(v[0], v[1], v[2]);
      c.bbox.add(v[3], v[4], v[5]);
      c.bbox_set = true;
      return;
    }
    if (target == kGL_DEFAULT_BBOX_CR) {
      c.bbox_set = false;
      return;
    }
    if (target == kGL_SCREEN_BBOX_CR) {
      log_warn_once("glChromiumParametervCR(GL_SCREEN_BBOX_CR) is not used by tilesort yet");
      return;
    }
    next_.glChromiumParametervCR(target, type, count, values);
  }

  void log_warn_once(const std::string& what) {
    if (warned_.insert(what).second) log_warn("tilesort: " + what);
  }

  // ---- matrices, tracked for bounds (and recorded into lists being compiled) ----
  void matrix_op(ListItem::Kind kind, const Mat4& m = identity(), GLenum mode = 0) {
    if (recording_) {
      cur_list_->items.push_back(ListItem{kind, Box{}, m, mode});
      return;
    }
    apply_matrix_op(cur_->matrices, kind, m, mode);
  }
  static void apply_matrix_op(MatrixState& ms, ListItem::Kind kind, const Mat4& m, GLenum mode) {
    switch (kind) {
      case ListItem::kLoad:
        ms.load(m);
        break;
      case ListItem::kMult:
        ms.mult(m);
        break;
      case ListItem::kPush:
        ms.push();
        break;
      case ListItem::kPop:
        ms.pop();
        break;
      case ListItem::kMode:
        ms.mode(mode);
        break;
      default:
        break;
    }
  }
  template <class T>
  static Mat4 to_mat(const T* m, bool transpose) {
    Mat4 r;
    for (int i = 0; i < 16; ++i)
      r[std::size_t(i)] = double(transpose ? m[(i % 4) * 4 + i / 4] : m[i]);
    return r;
  }

  void install_matrices() {
    DispatchTable& t = table;
    t.glMatrixMode = {[](void* s, GLenum m) {
                        self(s)->matrix_op(ListItem::kMode, identity(), m);
                        self(s)->next_.glMatrixMode(m);
                      },
                      this};
    t.glLoadIdentity = {[](void* s) {
                          self(s)->matrix_op(ListItem::kLoad);
                          self(s)->next_.glLoadIdentity();
                        },
                        this};
    t.glPushMatrix = {[](void* s) {
                        self(s)->matrix_op(ListItem::kPush);
                        self(s)->next_.glPushMatrix();
                      },
                      this};
    t.glPopMatrix = {[](void* s) {
                       self(s)->matrix_op(ListItem::kPop);
                       self(s)->next_.glPopMatrix();
                     },
                     this};
#define TS_MATRIX(name, T, kind, transpose)                             \
  t.name = {[](void* s, const T* m) {                                   \
              self(s)->matrix_op(ListItem::kind, to_mat(m, transpose)); \
              self(s)->next_.name(m);                                   \
            },                                                          \
            this};
    TS_MATRIX(glLoadMatrixf, GLfloat, kLoad, false)
    TS_MATRIX(glLoadMatrixd, GLdouble, kLoad, false)
    TS_MATRIX(glMultMatrixf, GLfloat, kMult, false)
    TS_MATRIX(glMultMatrixd, GLdouble, kMult, false)
    TS_MATRIX(glLoadTransposeMatrixf, GLfloat, kLoad, true)
    TS_MATRIX(glLoadTransposeMatrixd, GLdouble, kLoad, true)
    TS_MATRIX(glMultTransposeMatrixf, GLfloat, kMult, true)
    TS_MATRIX(glMultTransposeMatrixd, GLdouble, kMult, true)
#undef TS_MATRIX
#define TS_XYZ(name, T, make)                                                  \
  t.name = {[](void* s, T x, T y, T z) {                                       \
              self(s)->matrix_op(ListItem::kMult, MatrixState::make(x, y, z)); \
              self(s)->next_.name(x, y, z);                                    \
            },                                                                 \
            this};
    TS_XYZ(glTranslatef, GLfloat, translate)
    TS_XYZ(glTranslated, GLdouble, translate)
    TS_XYZ(glScalef, GLfloat, scale)
    TS_XYZ(glScaled, GLdouble, scale)
#undef TS_XYZ
    t.glRotatef = {[](void* s, GLfloat a, GLfloat x, GLfloat y, GLfloat z) {
                     self(s)->matrix_op(ListItem::kMult, MatrixState::rotate(a, x, y, z));
                     self(s)->next_.glRotatef(a, x, y, z);
                   },
                   this};
    t.glRotated = {[](void* s, GLdouble a, GLdouble x, GLdouble y, GLdouble z) {
                     self(s)->matrix_op(ListItem::kMult, MatrixState::rotate(a, x, y, z));
                     self(s)->next_.glRotated(a, x, y, z);
                   },
                   this};
    t.glOrtho = {
        [](void* s, GLdouble l, GLdouble r, GLdouble b, GLdouble tp, GLdouble n, GLdouble f) {
          self(s)->matrix_op(ListItem::kMult, MatrixState::ortho(l, r, b, tp, n, f));
          self(s)->next_.glOrtho(l, r, b, tp, n, f);
        },
        this};
    t.glFrustum = {
        [](void* s, GLdouble l, GLdouble r, GLdouble b, GLdouble tp, GLdouble n, GLdouble f) {
          self(s)->matrix_op(ListItem::kMult, MatrixState::frustum(l, r, b, tp, n, f));
          self(s)->next_.glFrustum(l, r, b, tp, n, f);
        },
        this};
  }

  // ---- geometry: bounds, then the servers whose tiles they touch ----
  void vertex(double x, double y, double z, double w) {
    if (w != 1.0) {
      if (w == 0.0) {
        prim_unknown_ = true;
        return;
      }
      x /= w;
      y /= w;
      z /= w;
    }
    prim_box_.add(x, y, z);
  }

  // The window box of an object box under the current matrices and viewport, widened by
  // what points and wide lines draw beyond their vertices.
  WindowBox window_box(const Box& b) const {
    const ContextState& c = *cur_;
    double vp[4] = {double(c.viewport[0]), double(c.viewport[1]), double(c.viewport[2]),
                    double(c.viewport[3])};
    WindowBox wb = to_window(b, c.matrices.projection(), c.matrices.modelview(), vp);
    double margin = std::max(c.point_size, c.line_width) * 0.5 + 1.0;
    wb.x0 -= margin;
    wb.y0 -= margin;
    wb.x1 += margin;
    wb.y1 += margin;
    return wb;
  }

  // The servers (tiles) a draw with window box `wb` must reach.
  std::vector<bool> destinations(const WindowBox& wb) const {
    std::vector<bool> all(links_.size(), true);
    if (broadcast_ || wb.all || cur_->draw_fbo) return all;
    if (wb.none) return std::vector<bool>(links_.size(), false);
    double sx = scale_x(), sy = scale_y();
    int x0 = int(std::floor(wb.x0 * sx)), y0 = int(std::floor(wb.y0 * sy));
    int x1 = int(std::ceil(wb.x1 * sx)), y1 = int(std::ceil(wb.y1 * sy));
    return layout_.touched(Rect{x0, y0, x1 - x0, y1 - y0}, grid_);
  }

  // Where the current draw goes when its own vertices are not what bounds it.
  WindowBox override_box() const {
    WindowBox wb;
    if (cur_->bbox_set) return window_box(cur_->bbox);
    wb.all = true;
    wb.none = false;
    return wb;
  }
  bool bounds_unknowable() const {
    // In feedback and selection mode nothing is drawn, and server 0 must see every primitive.
    return (cur_->program != 0 && !cur_->bbox_set) || !cur_->matrices.known() ||
           render_mode_.mode() != 0x1C00;
  }

  // Server 0 wrote window coordinates of its tile (its viewport was moved by the tile's origin
  // and scaled to the mural): each vertex's x and y go back to the program's window.
  void feedback_to_window(GLenum type, GLfloat* v, GLsizei n) const {
    if (cur_->draw_fbo || links_.empty()) return;
    const Tile& t = layout_.tiles()[0];
    const double sx = scale_x(), sy = scale_y();
    // Values per vertex: GL_2D, GL_3D, GL_3D_COLOR, GL_3D_COLOR_TEXTURE, GL_4D_COLOR_TEXTURE
    // (RGBA colours: the servers' contexts are RGBA).
    static constexpr int kSize[] = {2, 3, 7, 11, 12};
    if (type < 0x0600 || type > 0x0604) return;
    const GLsizei size = kSize[type - 0x0600];
    auto vertex = [&](GLsizei at) {
      if (at + size > n) return;
      v[at] = GLfloat((v[at] + t.gl.x) / sx);
      v[at + 1] = GLfloat((v[at + 1] + t.gl.y) / sy);
    };
    GLsizei i = 0;
    while (i < n) {
      const auto token = GLint(v[i++]);
      GLsizei vertices = 0;
      switch (token) {
        case 0x0700:  // GL_PASS_THROUGH_TOKEN: one value, no vertex
          ++i;
          continue;
        case 0x0701:  // GL_POINT_TOKEN
        case 0x0704:  // GL_BITMAP_TOKEN
        case 0x0705:  // GL_DRAW_PIXEL_TOKEN
        case 0x0706:  // GL_COPY_PIXEL_TOKEN
          vertices = 1;
          break;
        case 0x0702:  // GL_LINE_TOKEN
        case 0x0707:  // GL_LINE_RESET_TOKEN
          vertices = 2;
          break;
        case 0x0703:  // GL_POLYGON_TOKEN: a count, then that many vertices
          if (i >= n) return;
          vertices = GLsizei(v[i++]);
          break;
        default:
          return;  // not a token: what follows cannot be read
      }
      for (GLsizei k = 0; k < vertices; ++k, i += size) vertex(i);
    }
  }

  // Sends what is in the packer (one draw) to `dest`, and its stripped form (the current
  // values it leaves behind) to the rest. `check_refused`: the draw may hold commands GL
  // refuses inside a primitive (see end()).
  void route_block(std::vector<bool> dest, bool strip_others, bool check_refused = false) {
    block_.clear();
    router_.record_into(&block_);
    packer_.flush();
    router_.record_into(nullptr);
    // A primitive holding what GL refuses inside it is GL's error on every server, and its
    // refused commands change nothing anywhere.
    if (check_refused && stripper_.refused_inside_begin(block_)) {
      dest.assign(links_.size(), true);
      strip_others = false;
    }
    std::vector<std::byte> stripped;
    bool have_stripped = false;
    for (std::size_t s = 0; s < links_.size(); ++s) {
      if (dest[s]) {
        ensure_bound_objects(int(s));
        router_.append(int(s), block_, Traffic::kGeometry);
      } else if (strip_others) {
        if (!have_stripped) {
          stripped = stripper_.strip(block_, &stripped_name);
          have_stripped = true;
        }
        if (!stripped.empty()) router_.append(int(s), stripped, Traffic::kState);
      }
    }
  }

  void begin(GLenum mode) {
    if (!recording_) flush_state();
    in_begin_ = true;
    prim_box_ = Box{};
    prim_unknown_ = false;
    next_.glBegin(mode);
  }

  void end() {
    in_begin_ = false;
    next_.glEnd();
    bool unknown = prim_unknown_ || bounds_unknowable();
    if (recording_) {
      if (cur_->bbox_set)
        cur_list_->items.push_back(ListItem{ListItem::kBox, cur_->bbox, {}, 0});
      else
        cur_list_->items.push_back(
            ListItem{unknown ? ListItem::kUnknown : ListItem::kBox, prim_box_, {}, 0});
      return;
    }
    WindowBox wb = cur_->bbox_set ? window_box(cur_->bbox)
                   : unknown      ? override_box()
                                  : window_box(prim_box_);
    // What GL refuses inside a primitive the begin/end guard refused before it came here,
    // unless a list called inside the primitive left the guard not knowing whether the
    // primitive went on (call_inside_primitive): only then is the block read for it.
    route_block(destinations(wb), true, prim_unknown_);
  }

  // A draw from arrays. Client arrays are expanded into Begin/End by ClientArrays, which
  // calls back into this table, so those are routed by their vertices; arrays in buffer
  // objects are bounded from the copy of the buffers kept here.
  template <class F>
  void array_draw(F&& inner, GLint first, GLsizei count, GLenum index_type, const void* indices,
                  bool instanced) {
    ContextState& c = cs();
    // Inside glBegin/glEnd a draw is GL's error: it stays in the primitive's block, whose
    // servers report it.
    if (in_begin_) return inner();
    if (c.vertex.enabled && c.vertex.buffer == 0 && c.vertex_array_object == 0 &&
        !bounds_unknowable() && !c.bbox_set) {
      if (recording_) return inner();
      flush_state();
      inner();  // expanded into Begin/End through this table, which routes it
      // A draw that also reads buffer objects is not expanded: it is encoded as it is, and
      // goes everywhere with the objects it may read.
      if (!packer_.empty()) route_block(std::vector<bool>(links_.size(), true), false);
      return;
    }
    if (!recording_) flush_state();
    WindowBox wb;
    Box box;
    if (c.bbox_set || bounds_unknowable() || instanced || !c.vertex.enabled ||
        c.vertex_array_object != 0 || !buffer_bounds(first, count, index_type, indices, &box)) {
      wb = override_box();
    } else {
      wb = window_box(box);
      if (recording_) cur_list_->items.push_back(ListItem{ListItem::kBox, box, {}, 0});
    }
    if (recording_) {
      if (wb.all) cur_list_->items.push_back(ListItem{ListItem::kUnknown, {}, {}, 0});
      inner();
      return;
    }
    inner();
    route_block(destinations(wb), false);
  }

  // Bounds of the vertices a draw from a buffer object reads, from the copy kept here.
  bool buffer_bounds(GLint first, GLsizei count, GLenum index_type, const void* indices, Box* box) {
    ContextState& c = cs();
    auto it = g_->buffer_data_.find(c.vertex.buffer);
    if (it == g_->buffer_data_.end() || count <= 0) return false;
    const BufferCopy& data = it->second;
    int comp = c.vertex.type == kGL_FLOAT ? 4 : c.vertex.type == 0x140A ? 8 : 0;  // GL_DOUBLE
    if (!comp || c.vertex.size < 2) return false;
    std::size_t stride =
        c.vertex.stride ? std::size_t(c.vertex.stride) : std::size_t(comp * c.vertex.size);
    auto add = [&](std::uint64_t i) -> bool {
      std::size_t at = c.vertex.offset + i * stride;
      if (at + std::size_t(comp * c.vertex.size) > data.size()) return false;
      double v[4] = {0, 0, 0, 1};
      for (int k = 0; k < c.vertex.size; ++k) {
        if (comp == 4) {
          float f;
          std::memcpy(&f, data.data() + at + std::size_t(k * 4), 4);
          v[k] = f;
        } else {
          std::memcpy(&v[k], data.data() + at + std::size_t(k * 8), 8);
        }
      }
      if (v[3] == 0) return false;
      box->add(v[0] / v[3], v[1] / v[3], v[2] / v[3]);
      return true;
    };
    if (index_type == 0) {
      for (GLint i = first; i < first + count; ++i)
        if (!add(std::uint64_t(i))) return false;
      return true;
    }
    int isize = index_type == 0x1401 ? 1 : index_type == 0x1403 ? 2 : index_type == 0x1405 ? 4 : 0;
    if (!isize) return false;
    const std::byte* src = nullptr;
    std::size_t avail = std::size_t(count) * std::size_t(isize);
    if (c.element_buffer) {
      auto e = g_->buffer_data_.find(c.element_buffer);
      std::uintptr_t off = reinterpret_cast<std::uintptr_t>(indices);
      if (e == g_->buffer_data_.end() || off + avail > e->second.size()) return false;
      src = e->second.data() + off;
    } else {
      src = static_cast<const std::byte*>(indices);
    }
    if (!src) return false;
    for (GLsizei i = 0; i < count; ++i) {
      std::uint32_t idx = 0;
      std::memcpy(&idx, src + std::size_t(i) * std::size_t(isize), std::size_t(isize));
      if (!add(idx)) return false;
    }
    return true;
  }

  void rect(double x1, double y1, double x2, double y2) {
    if (!recording_) flush_state();
    Box b;
    b.add(x1, y1, 0);
    b.add(x2, y2, 0);
    if (recording_) {
      cur_list_->items.push_back(
          ListItem{bounds_unknowable() ? ListItem::kUnknown : ListItem::kBox, b, {}, 0});
      packer::pack_glRectd(packer_, x1, y1, x2, y2);
      return;
    }
    packer::pack_glRectd(packer_, x1, y1, x2, y2);
    route_block(destinations(bounds_unknowable() ? override_box() : window_box(b)), false);
  }

  void install_geometry() {
    DispatchTable& t = table;
    t.glBegin = {[](void* s, GLenum mode) { self(s)->begin(mode); }, this};
    t.glEnd = {[](void* s) { self(s)->end(); }, this};
#define TS_V2(name, T)                                     \
  t.name = {[](void* s, T x, T y) {                        \
              self(s)->vertex(double(x), double(y), 0, 1); \
              self(s)->next_.name(x, y);                   \
            },                                             \
            this};
#define TS_V3(name, T)                                             \
  t.name = {[](void* s, T x, T y, T z) {                           \
              self(s)->vertex(double(x), double(y), double(z), 1); \
              self(s)->next_.name(x, y, z);                        \
            },                                                     \
            this};
#define TS_V4(name, T)                                                     \
  t.name = {[](void* s, T x, T y, T z, T w) {                              \
              self(s)->vertex(double(x), double(y), double(z), double(w)); \
              self(s)->next_.name(x, y, z, w);                             \
            },                                                             \
            this};
#define TS_VV(name, T, n)                                                                       \
  t.name = {[](void* s, const T* v) {                                                           \
              self(s)->vertex(double(v[0]), double(v[1]), n > 2 ? double(v[n > 2 ? 2 : 0]) : 0, \
                              n > 3 ? double(v[n > 3 ? 3 : 0]) : 1);                            \
              self(s)->next_.name(v);                                                           \
            },                                                                                  \
            this};
#define TS_VERTEX_TYPE(c, T) \
  TS_V2(glVertex2##c, T)     \
  TS_V3(glVertex3##c, T)     \
  TS_V4(glVertex4##c, T)     \
  TS_VV(glVertex2##c##v, T, 2) TS_VV(glVertex3##c##v, T, 3) TS_VV(glVertex4##c##v, T, 4)
    TS_VERTEX_TYPE(d, GLdouble)
    TS_VERTEX_TYPE(f, GLfloat)
    TS_VERTEX_TYPE(i, GLint)
    TS_VERTEX_TYPE(s, GLshort)
#undef TS_VERTEX_TYPE
#undef TS_V2
#undef TS_V3
#undef TS_V4
#undef TS_VV
#define TS_RECT(name, T)                                                                \
  t.name = {[](void* s, T a, T b, T c, T d) {                                           \
              self(s)->rect(double(a), double(b), double(c), double(d));                \
            },                                                                          \
            this};                                                                      \
  t.name##v = {[](void* s, const T* a, const T* b) {                                    \
                 self(s)->rect(double(a[0]), double(a[1]), double(b[0]), double(b[1])); \
               },                                                                       \
               this};
    TS_RECT(glRectd, GLdouble)
    TS_RECT(glRectf, GLfloat)
    TS_RECT(glRecti, GLint)
    TS_RECT(glRects, GLshort)
#undef TS_RECT
    t.glDrawArrays = {[](void* s, GLenum mode, GLint first, GLsizei count) {
                        self(s)->array_draw(
                            [&] { self(s)->next_.glDrawArrays(mode, first, count); }, first, count,
                            0, nullptr, false);
                      },
                      this};
    t.glDrawElements = {[](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix) {
                          self(s)->array_draw(
                              [&] { self(s)->next_.glDrawElements(mode, count, type, ix); }, 0,
                              count, type, ix, false);
                        },
                        this};
    t.glDrawRangeElements = {
        [](void* s, GLenum mode, GLuint lo, GLuint hi, GLsizei count, GLenum type, const void* ix) {
          self(s)->array_draw(
              [&] { self(s)->next_.glDrawRangeElements(mode, lo, hi, count, type, ix); }, 0, count,
              type, ix, false);
        },
        this};
    t.glDrawArraysInstanced = {
        [](void* s, GLenum mode, GLint first, GLsizei count, GLsizei n) {
          if (self(s)->refused_in_list()) return;
          self(s)->array_draw([&] { self(s)->next_.glDrawArraysInstanced(mode, first, count, n); },
                              first, count, 0, nullptr, true);
        },
        this};
    t.glDrawElementsInstanced = {
        [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLsizei n) {
          if (self(s)->refused_in_list()) return;
          self(s)->array_draw(
              [&] { self(s)->next_.glDrawElementsInstanced(mode, count, type, ix, n); }, 0, count,
              type, ix, true);
        },
        this};
    // Base vertices and base instances move the vertices away from what the bounds see: the
    // draws go everywhere, as the instanced ones.
    t.glDrawArraysInstancedBaseInstance = {
        [](void* s, GLenum mode, GLint first, GLsizei count, GLsizei n, GLuint base) {
          if (self(s)->refused_in_list()) return;
          self(s)->array_draw(
              [&] {
                self(s)->next_.glDrawArraysInstancedBaseInstance(mode, first, count, n, base);
              },
              first, count, 0, nullptr, true);
        },
        this};
    t.glDrawElementsBaseVertex = {
        [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLint base) {
          self(s)->array_draw(
              [&] { self(s)->next_.glDrawElementsBaseVertex(mode, count, type, ix, base); }, 0,
              count, type, ix, true);
        },
        this};
    t.glDrawRangeElementsBaseVertex = {[](void* s, GLenum mode, GLuint lo, GLuint hi, GLsizei count,
                                          GLenum type, const void* ix, GLint base) {
                                         self(s)->array_draw(
                                             [&] {
                                               self(s)->next_.glDrawRangeElementsBaseVertex(
                                                   mode, lo, hi, count, type, ix, base);
                                             },
                                             0, count, type, ix, true);
                                       },
                                       this};
    t.glDrawElementsInstancedBaseVertex = {[](void* s, GLenum mode, GLsizei count, GLenum type,
                                              const void* ix, GLsizei n, GLint base) {
                                             if (self(s)->refused_in_list()) return;
                                             self(s)->array_draw(
                                                 [&] {
                                                   self(s)->next_.glDrawElementsInstancedBaseVertex(
                                                       mode, count, type, ix, n, base);
                                                 },
                                                 0, count, type, ix, true);
                                           },
                                           this};
    t.glDrawElementsInstancedBaseInstance = {
        [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLsizei n,
           GLuint base) {
          if (self(s)->refused_in_list()) return;
          self(s)->array_draw(
              [&] {
                self(s)->next_.glDrawElementsInstancedBaseInstance(mode, count, type, ix, n, base);
              },
              0, count, type, ix, true);
        },
        this};
    t.glDrawElementsInstancedBaseVertexBaseInstance = {
        [](void* s, GLenum mode, GLsizei count, GLenum type, const void* ix, GLsizei n,
           GLint basevertex, GLuint baseinstance) {
          if (self(s)->refused_in_list()) return;
          self(s)->array_draw(
              [&] {
                self(s)->next_.glDrawElementsInstancedBaseVertexBaseInstance(
                    mode, count, type, ix, n, basevertex, baseinstance);
              },
              0, count, type, ix, true);
        },
        this};
    // Array state, for bounds from buffer objects.
    t.glVertexPointer = {[](void* s, GLint size, GLenum type, GLsizei stride, const void* p) {
                           ContextState& c = self(s)->cs();
                           c.vertex.buffer = c.array_buffer;
                           c.vertex.size = size;
                           c.vertex.type = type;
                           c.vertex.stride = stride;
                           c.vertex.offset = reinterpret_cast<std::uintptr_t>(p);
                           self(s)->next_.glVertexPointer(size, type, stride, p);
                         },
                         this};
    // Client state is not compiled into lists: it changes at once. A vertex array object's
    // enables are its own, not those followed here (the default object's).
    t.glEnableClientState = {[](void* s, GLenum cap) {
                               ContextState& c = self(s)->cs();
                               if (cap == kGL_VERTEX_ARRAY) c.vertex.enabled = true;
                               if (!c.vertex_array_object) c.known.client_enable(cap, true);
                               self(s)->next_.glEnableClientState(cap);
                             },
                             this};
    t.glDisableClientState = {[](void* s, GLenum cap) {
                                ContextState& c = self(s)->cs();
                                if (cap == kGL_VERTEX_ARRAY) c.vertex.enabled = false;
                                if (!c.vertex_array_object) c.known.client_enable(cap, false);
                                self(s)->next_.glDisableClientState(cap);
                              },
                              this};
    t.glBindVertexArray = {[](void* s, GLuint vao) {
                             self(s)->cs().vertex_array_object = vao;
                             self(s)->next_.glBindVertexArray(vao);
                           },
                           this};
    // Drawn at the raster position, which only the servers know: every tile gets them.
    t.glBitmap = {[](void* s, GLsizei w, GLsizei h, GLfloat x, GLfloat y, GLfloat mx, GLfloat my,
                     const GLubyte* b) {
                    self(s)->flush_state();
                    self(s)->place_raster_positions();
                    self(s)->next_.glBitmap(w, h, x, y, mx, my, b);
                    if (!self(s)->recording_) self(s)->route_all(Traffic::kGeometry);
                  },
                  this};
    t.glDrawPixels = {[](void* s, GLsizei w, GLsizei h, GLenum format, GLenum type, const void* p) {
                        self(s)->flush_state();
                        if (!self(s)->recording_) self(s)->ensure_all_bound();
                        self(s)->place_raster_positions();
                        self(s)->next_.glDrawPixels(w, h, format, type, p);
                        if (!self(s)->recording_) self(s)->route_all(Traffic::kGeometry);
                      },
                      this};
  }

  void route_all(Traffic t) {
    router_.to_all(t);
    packer_.flush();
    router_.to_all(Traffic::kState);
  }

  // ---- retained objects ----
  GLuint bound_texture(GLenum target) const {
    auto it = cur_->textures.find({cur_->active_texture, target});
    return it == cur_->textures.end() ? 0 : it->second;
  }

  void ensure_texture(int s, GLuint name) {
    auto it = g_->textures_.find(name);
    if (it == g_->textures_.end()) return;
    Retained& r = it->second;
    std::uint64_t& have = g_->tex_have_[std::size_t(s)][name];
    if (r.seq <= have) return;
    GLenum target = r.target;
    GLuint restore = bound_texture(target);
    emit_to(s, Traffic::kTexture,
            [&](packer::Packer& p) { packer::pack_glBindTexture(p, target, name); });
    for (const Change& c : r.changes)
      if (c.seq > have) router_.append(s, c.bytes, Traffic::kTexture);
    emit_to(s, Traffic::kTexture,
            [&](packer::Packer& p) { packer::pack_glBindTexture(p, target, restore); });
    have = r.seq;
  }

  void ensure_buffer(int s, GLuint name) {
    auto it = g_->buffers_.find(name);
    if (it == g_->buffers_.end()) return;
    Retained& r = it->second;
    std::uint64_t& have = g_->buf_have_[std::size_t(s)][name];
    if (r.seq <= have) return;
    GLenum target = r.target;
    GLuint restore = target == kGL_ELEMENT_ARRAY_BUFFER ? cur_->element_buffer : cur_->array_buffer;
    emit_to(s, Traffic::kBuffer,
            [&](packer::Packer& p) { packer::pack_glBindBuffer(p, target, name); });
    for (const Change& c : r.changes)
      if (c.seq > have) router_.append(s, c.bytes, Traffic::kBuffer);
    emit_to(s, Traffic::kBuffer,
            [&](packer::Packer& p) { packer::pack_glBindBuffer(p, target, restore); });
    have = r.seq;
  }

  // What a draw on server `s` may use: the bound textures and every vertex or index buffer.
  void ensure_bound_objects(int s) {
    if (!cur_) return;
    if (cur_->textures_uncertain)
      for (auto& [name, r] : g_->textures_) ensure_texture(s, name);
    for (auto& [key, name] : cur_->textures)
      if (name) ensure_texture(s, name);
    for (auto& [name, r] : g_->buffers_) ensure_buffer(s, name);
  }
  void ensure_all_bound() {
    for (std::size_t s = 0; s < links_.size(); ++s) ensure_bound_objects(int(s));
  }
  void ensure_texture_everywhere(GLuint name) {
    for (std::size_t s = 0; s < links_.size(); ++s) ensure_texture(int(s), name);
  }
  // A texture attached to a framebuffer object: it stays whole on every server.
  void attach_texture(GLuint name) {
    flush_state();
    if (name) g_->attached_.insert(name);
    ensure_texture_everywhere(name);
  }
  // glPixelTransfer: what the next texture image definitions go through.
  void pixel_transfer(GLenum pname, GLfloat v) {
    if (!cur_) return;
    if (recording_) {  // the list may run at any later time
      cur_->pixel_transfer_uncertain = true;
      return;
    }
    // The scales (GL_RED_SCALE ... GL_DEPTH_SCALE, and the imaging subset's post-convolution
    // and post-colour-matrix ones) are 1 by default, everything else 0.
    const bool scale = (pname >= 0x0D14 && pname <= 0x0D1E && pname % 2 == 0 && pname != 0x0D16) ||
                       (pname >= 0x801C && pname <= 0x801F) || (pname >= 0x80B4 && pname <= 0x80B7);
    if (v == (scale ? 1.0f : 0.0f))
      cur_->pixel_transfer.erase(pname);
    else
      cur_->pixel_transfer[pname] = v;
  }
  // A command that defines part of the texture bound to `target`: kept with the texture, or
  // sent to every server when it cannot be replayed later (the default texture, a pixel
  // buffer as its source, pixel transfer that is not the default: a replay would meet the
  // pixel transfer state of its own time).
  template <class F>
  void texture_change(GLenum target, std::int64_t key, bool full, F&& inner) {
    GLenum base = base_target(target);
    GLuint name = is_proxy(target) || cur_->textures_uncertain ? 0 : bound_texture(base);
    const bool transfer = !cur_->pixel_transfer.empty() || cur_->pixel_transfer_uncertain;
    if (recording_ || name == 0 || pixels_.unpack_buffer != 0 || transfer) {
      if (name && !recording_) {
        flush_state();
        ensure_texture_everywhere(name);
      }
      inner();
      return;
    }
    flush_state();
    Retained& r = g_->textures_[name];
    r.target = base;
    Change& c = r.add(++seq_, key, full);
    router_.record_into(&c.bytes);
    inner();
    packer_.flush();
    router_.record_into(nullptr);
    // Servers that have the texture get this change with their next draw that uses it; a
    // texture a framebuffer object draws into or reads from must be whole everywhere now.
    if (g_->attached_.count(name)) ensure_texture_everywhere(name);
  }

  // The texture whose levels a definition of `target` changes, when that is known here;
  // otherwise 0, and what is known of every texture's levels is forgotten where the
  // definition may change one unseen (compiled into a list, or a binding not followed).
  GLuint follow_definition(GLenum target) {
    if (is_proxy(target)) return 0;
    if (recording_) g_->lists_define_images_ = true;
    if (recording_ || cur_->textures_uncertain) {
      g_->levels_.forget_all();
      return 0;
    }
    return bound_texture(base_target(target));
  }

  // A level defined as `ifmt` from data of `format` (0: nothing to check, as for compressed
  // and copied images). True when GL refuses the two together: the error is raised here,
  // as the servers would raise it only once a draw needs the kept-back definition.
  // `sizes_ok`: the sizes are not negative (GL_INVALID_VALUE comes first).
  bool image_refused(GLenum tg, GLint l, GLenum ifmt, GLenum format, bool sizes_ok) {
    GLuint name = follow_definition(tg);
    if (!name) return false;
    GLenum e = format && sizes_ok && l >= 0 ? LevelFormats::image_error(ifmt, format) : 0;
    if (e) {
      refuser_.raise(e);
      return true;
    }
    g_->levels_.define(name, tg, l, ifmt);
    return false;
  }

  // The same for a sub-image of `format` into a level whose internal format is known here.
  bool sub_image_refused(GLenum tg, GLint l, GLenum format, bool sizes_ok) {
    if (is_proxy(tg) || recording_ || cur_->textures_uncertain || !sizes_ok) return false;
    GLuint name = bound_texture(base_target(tg));
    GLenum e = name ? g_->levels_.sub_image_error(name, tg, l, format) : 0;
    if (e) refuser_.raise(e);
    return e != 0;
  }

  void storage_defined(GLenum tg, GLsizei levels, GLenum ifmt) {
    if (GLuint name = follow_definition(tg)) {
      if (levels > 0)
        g_->levels_.storage(name, tg, levels, ifmt);
      else
        g_->levels_.forget(name);
    }
  }

  // Points an alias's slot at the handler of its core command (same C signature).
  template <class A, class B>
  static void alias(A& a, const B& b) {
    static_assert(sizeof(A) == sizeof(B));
    a.fn = reinterpret_cast<typename A::Fn>(b.fn);
    a.self = b.self;
  }

  static std::int64_t image_key(GLenum target, GLint level) {
    return (std::int64_t(target) << 16) | std::int64_t(level);
  }

  void install_objects() {
    DispatchTable& t = table;
    t.glActiveTexture = {[](void* s, GLenum unit) {
                           self(s)->state_op({StateOp::kActiveTexture, unit});
                           self(s)->next_.glActiveTexture(unit);
                         },
                         this};
    t.glActiveTextureARB = {[](void* s, GLenum unit) {
                              self(s)->state_op({StateOp::kActiveTexture, unit});
                              self(s)->next_.glActiveTextureARB(unit);
                            },
                            this};
    t.glBindTexture = {[](void* s, GLenum target, GLuint name) {
                         TilesortSpu* ts = self(s);
                         if (name) ts->g_->textures_[name].target = target;
                         if (ts->recording_) ts->cur_list_->textures.insert(name);
                         ts->state_op({StateOp::kBindTexture, target, name});
                         ts->next_.glBindTexture(target, name);
                       },
                       this};
    t.glDeleteTextures = {[](void* s, GLsizei n, const GLuint* names) {
                            TilesortSpu* ts = self(s);
                            for (GLsizei i = 0; names && i < n; ++i) {
                              ts->g_->textures_.erase(names[i]);
                              ts->g_->levels_.forget(names[i]);
                              ts->g_->attached_.erase(names[i]);
                              for (auto& h : ts->g_->tex_have_) h.erase(names[i]);
                              for (auto& [k, v] : ts->cs().textures)
                                if (v == names[i]) v = 0;
                            }
                            ts->next_.glDeleteTextures(n, names);
                          },
                          this};
    t.glTexImage1D = {[](void* s, GLenum tg, GLint l, GLint ifmt, GLsizei w, GLint b, GLenum f,
                         GLenum ty, const void* p) {
                        if (self(s)->image_refused(tg, l, GLenum(ifmt), f, w >= 0)) return;
                        self(s)->texture_change(tg, image_key(tg, l), true, [&] {
                          self(s)->next_.glTexImage1D(tg, l, ifmt, w, b, f, ty, p);
                        });
                      },
                      this};
    t.glTexImage2D = {[](void* s, GLenum tg, GLint l, GLint ifmt, GLsizei w, GLsizei h, GLint b,
                         GLenum f, GLenum ty, const void* p) {
                        if (self(s)->image_refused(tg, l, GLenum(ifmt), f, w >= 0 && h >= 0))
                          return;
                        self(s)->texture_change(tg, image_key(tg, l), true, [&] {
                          self(s)->next_.glTexImage2D(tg, l, ifmt, w, h, b, f, ty, p);
                        });
                      },
                      this};
    t.glTexImage3D = {
        [](void* s, GLenum tg, GLint l, GLint ifmt, GLsizei w, GLsizei h, GLsizei d, GLint b,
           GLenum f, GLenum ty, const void* p) {
          if (self(s)->image_refused(tg, l, GLenum(ifmt), f, w >= 0 && h >= 0 && d >= 0)) return;
          self(s)->texture_change(tg, image_key(tg, l), true, [&] {
            self(s)->next_.glTexImage3D(tg, l, ifmt, w, h, d, b, f, ty, p);
          });
        },
        this};
    t.glTexSubImage1D = {
        [](void* s, GLenum tg, GLint l, GLint x, GLsizei w, GLenum f, GLenum ty, const void* p) {
          if (self(s)->sub_image_refused(tg, l, f, w >= 0)) return;
          self(s)->texture_change(tg, image_key(tg, l), false,
                                  [&] { self(s)->next_.glTexSubImage1D(tg, l, x, w, f, ty, p); });
        },
        this};
    t.glTexSubImage2D = {[](void* s, GLenum tg, GLint l, GLint x, GLint y, GLsizei w, GLsizei h,
                            GLenum f, GLenum ty, const void* p) {
                           if (self(s)->sub_image_refused(tg, l, f, w >= 0 && h >= 0)) return;
                           self(s)->texture_change(tg, image_key(tg, l), false, [&] {
                             self(s)->next_.glTexSubImage2D(tg, l, x, y, w, h, f, ty, p);
                           });
                         },
                         this};
    t.glTexSubImage3D = {[](void* s, GLenum tg, GLint l, GLint x, GLint y, GLint z, GLsizei w,
                            GLsizei h, GLsizei d, GLenum f, GLenum ty, const void* p) {
                           if (self(s)->sub_image_refused(tg, l, f, w >= 0 && h >= 0 && d >= 0))
                             return;
                           self(s)->texture_change(tg, image_key(tg, l), false, [&] {
                             self(s)->next_.glTexSubImage3D(tg, l, x, y, z, w, h, d, f, ty, p);
                           });
                         },
                         this};
#define TS_TEXPARAM(name, T)                                                       \
  t.name = {[](void* s, GLenum tg, GLenum pname, T v) {                            \
              self(s)->texture_change(tg, (std::int64_t(1) << 40) | pname, true,   \
                                      [&] { self(s)->next_.name(tg, pname, v); }); \
            },                                                                     \
            this};
    TS_TEXPARAM(glTexParameteri, GLint)
    TS_TEXPARAM(glTexParameterf, GLfloat)
    TS_TEXPARAM(glTexParameteriv, const GLint*)
    TS_TEXPARAM(glTexParameterfv, const GLfloat*)
#undef TS_TEXPARAM
    t.glGenerateMipmap = {[](void* s, GLenum tg) {
                            if (GLuint name = self(s)->follow_definition(tg))
                              self(s)->g_->levels_.forget(name);
                            self(s)->texture_change(tg, 0, false,
                                                    [&] { self(s)->next_.glGenerateMipmap(tg); });
                          },
                          this};
    t.glCopyTexImage2D = {[](void* s, GLenum tg, GLint l, GLenum ifmt, GLint x, GLint y, GLsizei w,
                             GLsizei h, GLint b) {
                            self(s)->image_refused(tg, l, ifmt, 0, true);
                            self(s)->copy_tex_image(tg, l, ifmt, x, y, w, h, b);
                          },
                          this};
    t.glCopyTexSubImage2D = {
        [](void* s, GLenum tg, GLint l, GLint xo, GLint yo, GLint x, GLint y, GLsizei w,
           GLsizei h) { self(s)->copy_tex_sub_image(tg, l, xo, yo, x, y, w, h); },
        this};
    t.glCompressedTexImage1D = {
        [](void* s, GLenum tg, GLint l, GLenum ifmt, GLsizei w, GLint b, GLsizei n, const void* p) {
          self(s)->image_refused(tg, l, ifmt, 0, true);
          self(s)->texture_change(tg, image_key(tg, l), true, [&] {
            self(s)->next_.glCompressedTexImage1D(tg, l, ifmt, w, b, n, p);
          });
        },
        this};
    t.glCompressedTexImage2D = {[](void* s, GLenum tg, GLint l, GLenum ifmt, GLsizei w, GLsizei h,
                                   GLint b, GLsizei n, const void* p) {
                                  self(s)->image_refused(tg, l, ifmt, 0, true);
                                  self(s)->texture_change(tg, image_key(tg, l), true, [&] {
                                    self(s)->next_.glCompressedTexImage2D(tg, l, ifmt, w, h, b, n,
                                                                          p);
                                  });
                                },
                                this};
    t.glCompressedTexImage3D = {[](void* s, GLenum tg, GLint l, GLenum ifmt, GLsizei w, GLsizei h,
                                   GLsizei d, GLint b, GLsizei n, const void* p) {
                                  self(s)->image_refused(tg, l, ifmt, 0, true);
                                  self(s)->texture_change(tg, image_key(tg, l), true, [&] {
                                    self(s)->next_.glCompressedTexImage3D(tg, l, ifmt, w, h, d, b,
                                                                          n, p);
                                  });
                                },
                                this};
    t.glCompressedTexSubImage2D = {[](void* s, GLenum tg, GLint l, GLint x, GLint y, GLsizei w,
                                      GLsizei h, GLenum f, GLsizei n, const void* p) {
                                     self(s)->texture_change(tg, image_key(tg, l), false, [&] {
                                       self(s)->next_.glCompressedTexSubImage2D(tg, l, x, y, w, h,
                                                                                f, n, p);
                                     });
                                   },
                                   this};
    t.glTexStorage1D = {[](void* s, GLenum tg, GLsizei n, GLenum f, GLsizei w) {
                          self(s)->storage_defined(tg, n, f);
                          self(s)->texture_change(tg, Retained::kAllKeys, true, [&] {
                            self(s)->next_.glTexStorage1D(tg, n, f, w);
                          });
                        },
                        this};
    t.glTexStorage2D = {[](void* s, GLenum tg, GLsizei n, GLenum f, GLsizei w, GLsizei h) {
                          self(s)->storage_defined(tg, n, f);
                          self(s)->texture_change(tg, Retained::kAllKeys, true, [&] {
                            self(s)->next_.glTexStorage2D(tg, n, f, w, h);
                          });
                        },
                        this};
    t.glTexStorage3D = {
        [](void* s, GLenum tg, GLsizei n, GLenum f, GLsizei w, GLsizei h, GLsizei d) {
          self(s)->storage_defined(tg, n, f);
          self(s)->texture_change(tg, Retained::kAllKeys, true,
                                  [&] { self(s)->next_.glTexStorage3D(tg, n, f, w, h, d); });
        },
        this};
    // A texture a framebuffer object draws into changes on the servers themselves: from then
    // on every server must hold it, so its definition goes everywhere first.
#define TS_FB_TEXTURE(name, ...)                                                             \
  t.name = {[](void* s, GLenum a, GLenum b, GLenum c, GLuint tex, GLint level __VA_ARGS__) { \
              self(s)->attach_texture(tex);                                                  \
              self(s)->next_.name(a, b, c, tex, level TS_FB_REST);                           \
            },                                                                               \
            this};
#define TS_FB_REST
    TS_FB_TEXTURE(glFramebufferTexture1D)
    TS_FB_TEXTURE(glFramebufferTexture2D)
    TS_FB_TEXTURE(glFramebufferTexture1DEXT)
    TS_FB_TEXTURE(glFramebufferTexture2DEXT)
#undef TS_FB_REST
#define TS_FB_REST , z
    TS_FB_TEXTURE(glFramebufferTexture3D, , GLint z)
    TS_FB_TEXTURE(glFramebufferTexture3DEXT, , GLint z)
#undef TS_FB_REST
#undef TS_FB_TEXTURE
#define TS_FB_LAYER(name)                                                           \
  t.name = {[](void* s, GLenum a, GLenum b, GLuint tex, GLint level, GLint layer) { \
              self(s)->attach_texture(tex);                                         \
              self(s)->next_.name(a, b, tex, level, layer);                         \
            },                                                                      \
            this};
    TS_FB_LAYER(glFramebufferTextureLayer)
    TS_FB_LAYER(glFramebufferTextureLayerEXT)
#undef TS_FB_LAYER
    t.glFramebufferTexture = {[](void* s, GLenum a, GLenum b, GLuint tex, GLint level) {
                                self(s)->attach_texture(tex);
                                self(s)->next_.glFramebufferTexture(a, b, tex, level);
                              },
                              this};
    // Extension names of the same commands take the same way (the servers get the core
    // command, which GL defines to be the same).
    alias(t.glBindTextureEXT, t.glBindTexture);
    alias(t.glDeleteTexturesEXT, t.glDeleteTextures);
    alias(t.glTexImage3DEXT, t.glTexImage3D);
    alias(t.glTexSubImage1DEXT, t.glTexSubImage1D);
    alias(t.glTexSubImage2DEXT, t.glTexSubImage2D);
    alias(t.glTexSubImage3DEXT, t.glTexSubImage3D);
    alias(t.glGenerateMipmapEXT, t.glGenerateMipmap);
    alias(t.glCompressedTexImage1DARB, t.glCompressedTexImage1D);
    alias(t.glCompressedTexImage2DARB, t.glCompressedTexImage2D);
    alias(t.glCompressedTexImage3DARB, t.glCompressedTexImage3D);
    alias(t.glCompressedTexSubImage2DARB, t.glCompressedTexSubImage2D);
    alias(t.glCopyTexImage2DEXT, t.glCopyTexImage2D);
    alias(t.glCopyTexSubImage2DEXT, t.glCopyTexSubImage2D);
    // Buffer objects: a copy is kept here for bounds and for mapping.
    t.glBindBuffer = {[](void* s, GLenum target, GLuint b) {
                        TilesortSpu* ts = self(s);
                        if (target == kGL_ARRAY_BUFFER) ts->cs().array_buffer = b;
                        if (target == kGL_ELEMENT_ARRAY_BUFFER) ts->cs().element_buffer = b;
                        if (target == kGL_COPY_READ_BUFFER) ts->cs().copy_read_buffer = b;
                        if (target == kGL_COPY_WRITE_BUFFER) ts->cs().copy_write_buffer = b;
                        ts->next_.glBindBuffer(target, b);
                      },
                      this};
    t.glBufferData = {[](void* s, GLenum target, GLsizeiptr size, const void* data, GLenum usage) {
                        self(s)->buffer_change(target, 0, size, data, true, [&] {
                          self(s)->next_.glBufferData(target, size, data, usage);
                        });
                      },
                      this};
    t.glBufferSubData = {
        [](void* s, GLenum target, GLintptr off, GLsizeiptr size, const void* data) {
          self(s)->buffer_change(target, off, size, data, false,
                                 [&] { self(s)->next_.glBufferSubData(target, off, size, data); });
        },
        this};
    t.glDeleteBuffers = {[](void* s, GLsizei n, const GLuint* names) {
                           TilesortSpu* ts = self(s);
                           for (GLsizei i = 0; names && i < n; ++i) {
                             ts->g_->buffers_.erase(names[i]);
                             ts->g_->buffer_data_.erase(names[i]);
                             for (auto& h : ts->g_->buf_have_) h.erase(names[i]);
                           }
                           ts->next_.glDeleteBuffers(n, names);
                         },
                         this};
    t.glMapBuffer = {[](void* s, GLenum target, GLenum access) -> void* {
                       auto it = self(s)->g_->buffer_data_.find(self(s)->bound_buffer(target));
                       // GL_READ_ONLY, GL_WRITE_ONLY, GL_READ_WRITE as glMapBufferRange bits;
                       // the application side raises GL's error for anything else.
                       GLbitfield bits = access == 0x88B8   ? 0x1
                                         : access == 0x88B9 ? 0x2
                                         : access == 0x88BA ? 0x3
                                                            : 0;
                       if (it == self(s)->g_->buffer_data_.end() || it->second.empty() || !bits)
                         return self(s)->next_.glMapBuffer(target, access);
                       return self(s)->map_buffer(target, 0, GLsizeiptr(it->second.size()), bits);
                     },
                     this};
    t.glMapBufferRange = {
        [](void* s, GLenum target, GLintptr off, GLsizeiptr len, GLbitfield access) -> void* {
          return self(s)->map_buffer(target, off, len, access);
        },
        this};
    t.glUnmapBuffer = {
        [](void* s, GLenum target) -> GLboolean { return self(s)->unmap_buffer(target); }, this};
    t.glCopyBufferSubData = {
        [](void* s, GLenum rt, GLenum wt, GLintptr ro, GLintptr wo, GLsizeiptr n) {
          TilesortSpu* ts = self(s);
          ts->buffer_copy(ts->buffer_bound_to(rt), ts->buffer_bound_to(wt), ro, wo, n,
                          [&] { ts->next_.glCopyBufferSubData(rt, wt, ro, wo, n); });
        },
        this};
    t.glCopyNamedBufferSubData = {
        [](void* s, GLuint rb, GLuint wb, GLintptr ro, GLintptr wo, GLsizeiptr n) {
          self(s)->buffer_copy(rb, wb, ro, wo, n,
                               [&] { self(s)->next_.glCopyNamedBufferSubData(rb, wb, ro, wo, n); });
        },
        this};
    alias(t.glBindBufferARB, t.glBindBuffer);
    alias(t.glBufferDataARB, t.glBufferData);
    alias(t.glBufferSubDataARB, t.glBufferSubData);
    alias(t.glDeleteBuffersARB, t.glDeleteBuffers);
    alias(t.glMapBufferARB, t.glMapBuffer);
    alias(t.glUnmapBufferARB, t.glUnmapBuffer);
    // Display lists.
    t.glNewList = {[](void* s, GLuint list, GLenum mode) { self(s)->new_list(list, mode); }, this};
    t.glEndList = {[](void* s) { self(s)->end_list(); }, this};
    t.glCallList = {[](void* s, GLuint list) { self(s)->call_list(list); }, this};
    t.glCallLists = {[](void* s, GLsizei n, GLenum type, const void* lists) {
                       self(s)->call_lists(n, type, lists);
                     },
                     this};
    t.glDeleteLists = {[](void* s, GLuint first, GLsizei range) {
                         TilesortSpu* ts = self(s);
                         for (GLsizei i = 0; i < range; ++i) {
                           ts->g_->lists_.erase(first + GLuint(i));
                           for (auto& h : ts->g_->list_have_) h.erase(first + GLuint(i));
                           for (auto& h : ts->g_->stripped_have_) h.erase(first + GLuint(i));
                         }
                         ts->next_.glDeleteLists(first, range);
                         if (range > 0) ts->next_.glDeleteLists(stripped_name(first), range);
                       },
                       this};
  }

  template <class F>
  void buffer_change(GLenum target, GLintptr off, GLsizeiptr size, const void* data, bool full,
                     F&& inner) {
    GLuint name = target == kGL_ARRAY_BUFFER           ? cur_->array_buffer
                  : target == kGL_ELEMENT_ARRAY_BUFFER ? cur_->element_buffer
                                                       : 0;
    if (name && size >= 0) {
      BufferCopy& copy = g_->buffer_data_[name];
      if (full) copy.assign(std::size_t(size), std::byte{0});
      if (data && std::size_t(off) + std::size_t(size) <= copy.size())
        std::memcpy(copy.data() + off, data, std::size_t(size));
    }
    if (recording_ || name == 0) {
      inner();
      return;
    }
    flush_state();
    Retained& r = g_->buffers_[name];
    r.target = target;
    Change& c = r.add(++seq_, full ? Retained::kAllKeys : 0, full);
    router_.record_into(&c.bytes);
    inner();
    packer_.flush();
    router_.record_into(nullptr);
  }

  // Copies between buffer objects run on every server at once, after each has every kept
  // buffer whole: kept, the copy would run on a server when it next draws, by when the
  // source may be deleted or changed. The copy kept here of the destination follows.
  template <class F>
  void buffer_copy(GLuint read, GLuint write, GLintptr ro, GLintptr wo, GLsizeiptr n, F&& inner) {
    if (!recording_) {
      flush_state();
      for (std::size_t s = 0; s < links_.size(); ++s)
        for (auto& [name, r] : g_->buffers_) ensure_buffer(int(s), name);
    }
    inner();
    auto w = g_->buffer_data_.find(write);
    if (recording_ || w == g_->buffer_data_.end()) return;
    auto r = g_->buffer_data_.find(read);
    if (read && r != g_->buffer_data_.end() && ro >= 0 && wo >= 0 && n >= 0 &&
        std::size_t(ro) + std::size_t(n) <= r->second.size() &&
        std::size_t(wo) + std::size_t(n) <= w->second.size())
      std::memmove(w->second.data() + wo, r->second.data() + ro, std::size_t(n));
    else
      g_->buffer_data_.erase(w);  // not known here now: mapping it reads server 0's
  }
  GLuint buffer_bound_to(GLenum target) const {
    switch (target) {
      case kGL_COPY_READ_BUFFER:
        return cur_->copy_read_buffer;
      case kGL_COPY_WRITE_BUFFER:
        return cur_->copy_write_buffer;
    }
    return bound_buffer(target);
  }

  // A mapping is the copy kept here; unmapping sends what may have been written.
  GLuint bound_buffer(GLenum target) const {
    return target == kGL_ARRAY_BUFFER           ? cur_->array_buffer
           : target == kGL_ELEMENT_ARRAY_BUFFER ? cur_->element_buffer
                                                : 0;
  }
  void* map_buffer(GLenum target, GLintptr off, GLsizeiptr len, GLbitfield access) {
    GLuint name = bound_buffer(target);
    auto it = g_->buffer_data_.find(name);
    if (!name || it == g_->buffer_data_.end() || off < 0 || std::size_t(off) > it->second.size()) {
      // No copy here (a pixel buffer, say): read from server 0, written back to every server.
      return pack::map_buffer_range(&names_, target, off, len, access);
    }
    if (!pack::map_range_allowed(&names_, target, off, len, access, GLsizeiptr(it->second.size())))
      return nullptr;
    mapped_[target] = {name, off, len};
    // Known to the application side too, which answers the mapping queries.
    pack::ClientNames::Mapping& m = names_.mapped[target];
    m.buffer = name;
    m.offset = off;
    m.length = len;
    m.access = access;
    m.pointer = it->second.data() + off;
    return m.pointer;
  }
  GLboolean unmap_buffer(GLenum target) {
    auto m = mapped_.find(target);
    if (m == mapped_.end()) return pack::unmap_buffer(&names_, target);
    auto [name, off, len] = m->second;
    mapped_.erase(m);
    names_.mapped.erase(target);
    const std::byte* data = g_->buffer_data_[name].data() + off;
    buffer_change(target, off, len, nullptr, false,
                  [&] { next_.glBufferSubData(target, off, len, data); });
    return 1;
  }

  // ---- shaders that read gl_FragCoord ----
  // A fragment shader's gl_FragCoord is in the server window's coordinates; rewritten
  // (frag_coord.h), it reads the program's. After a program with such a shader is linked,
  // server 0 is asked once where the offset uniform is. Where every server has
  // glProgramUniform (ARB_separate_shader_objects), each gets its value for every such
  // program at the link and whenever the framebuffer binding or the tiles change, so which
  // program is in use (glUseProgram compiled into a list too) does not matter; elsewhere
  // the value is set at glUseProgram, for the program in use.
  void install_shaders() {
    DispatchTable& t = table;
    t.glCreateShader = {[](void* s, GLenum type) -> GLuint {
                          GLuint n = self(s)->next_.glCreateShader(type);
                          if (n) self(s)->g_->shader_types_[n] = type;
                          return n;
                        },
                        this};
    t.glShaderSource = {
        [](void* s, GLuint shader, GLsizei count, const GLchar* const* strings,
           const GLint* lengths) { self(s)->shader_source(shader, count, strings, lengths); },
        this};
    t.glAttachShader = {[](void* s, GLuint program, GLuint shader) {
                          self(s)->g_->program_shaders_[program].insert(shader);
                          self(s)->next_.glAttachShader(program, shader);
                        },
                        this};
    t.glDetachShader = {[](void* s, GLuint program, GLuint shader) {
                          self(s)->g_->program_shaders_[program].erase(shader);
                          self(s)->next_.glDetachShader(program, shader);
                        },
                        this};
    t.glLinkProgram = {[](void* s, GLuint program) { self(s)->link_program(program); }, this};
    t.glDeleteProgram = {[](void* s, GLuint program) {
                           self(s)->g_->program_shaders_.erase(program);
                           self(s)->g_->frag_coord_programs_.erase(program);
                           self(s)->next_.glDeleteProgram(program);
                         },
                         this};
    t.glDeleteShader = {[](void* s, GLuint shader) {
                          self(s)->g_->shader_types_.erase(shader);
                          self(s)->g_->frag_coord_shaders_.erase(shader);
                          self(s)->next_.glDeleteShader(shader);
                        },
                        this};
    // The program sees its own source (glmark2 checks its length).
    t.glGetShaderiv = {[](void* s, GLuint shader, GLenum pname, GLint* v) {
                         if (!self(s)->own_source_length(shader, pname, v))
                           self(s)->next_.glGetShaderiv(shader, pname, v);
                       },
                       this};
    t.glGetShaderSource = {[](void* s, GLuint shader, GLsizei size, GLsizei* length, GLchar* out) {
                             auto it = self(s)->g_->frag_coord_shaders_.find(shader);
                             if (it == self(s)->g_->frag_coord_shaders_.end() || size < 0) {
                               self(s)->next_.glGetShaderSource(shader, size, length, out);
                               return;
                             }
                             const std::string& src = it->second;
                             GLsizei n =
                                 size > 0 ? std::min<GLsizei>(GLsizei(src.size()), size - 1) : 0;
                             if (out && size > 0) {
                               std::memcpy(out, src.data(), std::size_t(n));
                               out[n] = 0;
                             }
                             if (length) *length = n;
                           },
                           this};
    // ARB_shader_objects: the same objects under other names (GLhandleARB is a GLuint here).
    alias(t.glCreateShaderObjectARB, t.glCreateShader);
    alias(t.glShaderSourceARB, t.glShaderSource);
    alias(t.glAttachObjectARB, t.glAttachShader);
    alias(t.glDetachObjectARB, t.glDetachShader);
    alias(t.glLinkProgramARB, t.glLinkProgram);
    alias(t.glGetShaderSourceARB, t.glGetShaderSource);
    t.glDeleteObjectARB = {[](void* s, GLhandleARB obj) {
                             TilesortSpu* ts = self(s);
                             ts->g_->program_shaders_.erase(GLuint(obj));
                             ts->g_->frag_coord_programs_.erase(GLuint(obj));
                             ts->g_->shader_types_.erase(GLuint(obj));
                             ts->g_->frag_coord_shaders_.erase(GLuint(obj));
                             ts->next_.glDeleteObjectARB(obj);
                           },
                           this};
    t.glGetObjectParameterivARB = {[](void* s, GLhandleARB obj, GLenum pname, GLint* v) {
                                     if (!self(s)->own_source_length(GLuint(obj), pname, v))
                                       self(s)->next_.glGetObjectParameterivARB(obj, pname, v);
                                   },
                                   this};
  }

  // GL_SHADER_SOURCE_LENGTH (GL_OBJECT_SHADER_SOURCE_LENGTH_ARB) of a rewritten shader: the
  // program's own source's, with its NUL. False for anything else.
  bool own_source_length(GLuint shader, GLenum pname, GLint* v) const {
    auto it = g_->frag_coord_shaders_.find(shader);
    if (it == g_->frag_coord_shaders_.end() || !v || pname != 0x8B88) return false;
    *v = GLint(it->second.size() + 1);
    return true;
  }

  void shader_source(GLuint shader, GLsizei count, const GLchar* const* strings,
                     const GLint* lengths) {
    auto type = g_->shader_types_.find(shader);
    std::string joined, rewritten;
    if (type != g_->shader_types_.end() && type->second == 0x8B30 /* GL_FRAGMENT_SHADER */ &&
        strings && count > 0) {
      for (GLsizei i = 0; i < count; ++i) {
        if (!strings[i]) continue;
        if (lengths && lengths[i] >= 0)
          joined.append(strings[i], static_cast<std::size_t>(lengths[i]));
        else
          joined.append(strings[i]);
      }
    }
    if (!joined.empty() && rewrite_frag_coord(joined, &rewritten, cur_->es)) {
      g_->frag_coord_shaders_[shader] = joined;
      const GLchar* one = rewritten.c_str();
      next_.glShaderSource(shader, 1, &one, nullptr);
      return;
    }
    g_->frag_coord_shaders_.erase(shader);
    next_.glShaderSource(shader, count, strings, lengths);
  }

  void link_program(GLuint program) {
    next_.glLinkProgram(program);
    g_->frag_coord_programs_.erase(program);
    auto it = g_->program_shaders_.find(program);
    bool rewritten = false;
    if (it != g_->program_shaders_.end())
      for (GLuint sh : it->second) rewritten = rewritten || g_->frag_coord_shaders_.count(sh);
    if (!rewritten) return;
    // One round trip a link; every server runs the same Mesa on the same source, so the
    // location is the same everywhere.
    GLint loc = table.glGetUniformLocation(program, kFragCoordUniform);
    if (loc < 0) return;
    g_->frag_coord_programs_[program] = loc;
    // Linking resets the program's uniforms.
    if (program_uniform_)
      emit_frag_coord_offsets(program, loc);
    else if (cur_ && cur_->program == program)
      emit_frag_coord_offsets();
  }

  // At glUseProgram and when the tiles or the framebuffer binding change.
  void emit_frag_coord_offsets(bool use_program = false) {
    if (recording_ || !cur_) return;
    if (program_uniform_) {
      if (use_program) return;  // the values are the program's already
      for (auto& [program, loc] : g_->frag_coord_programs_) emit_frag_coord_offsets(program, loc);
      return;
    }
    auto it = g_->frag_coord_programs_.find(cur_->program);
    if (it != g_->frag_coord_programs_.end()) emit_frag_coord_offsets(it->first, it->second);
  }

  // One program's offset uniform, on every server: by glProgramUniform4f where the servers
  // have it, else by glUniform4f of the program in use (which must be `program`).
  void emit_frag_coord_offsets(GLuint program, GLint loc) {
    if (recording_ || !cur_) return;
    flush_state();
    for (std::size_t s = 0; s < links_.size(); ++s) {
      const Tile& t = layout_.tiles()[s];
      bool fbo = cur_->draw_fbo != 0;
      GLfloat ox = fbo ? 0 : GLfloat(t.gl.x), oy = fbo ? 0 : GLfloat(t.gl.y);
      GLfloat kx = fbo ? 1 : GLfloat(1 / scale_x()), ky = fbo ? 1 : GLfloat(1 / scale_y());
      emit_to(int(s), Traffic::kState, [&](packer::Packer& p) {
        if (program_uniform_)
          packer::pack_glProgramUniform4f(p, program, loc, ox, oy, kx, ky);
        else
          packer::pack_glUniform4f(p, loc, ox, oy, kx, ky);
      });
    }
  }

  // ---- display lists ----
  void new_list(GLuint list, GLenum mode) {
    if (recording_) {
      next_.glNewList(list, mode);  // the server reports GL's error
      return;
    }
    flush_state();
    ListRecord& r = g_->lists_[list];
    std::uint64_t v = r.version + 1;
    r = ListRecord{};
    r.version = v;
    cur_list_ = &r;
    cur_list_name_ = list;
    list_mode_ = mode;
    recording_ = &r.body;
    router_.record_into(recording_);
  }

  void end_list() {
    if (!recording_) {
      next_.glEndList();
      return;
    }
    // Inside a glBegin that runs (GL_COMPILE_AND_EXECUTE) glEndList is GL's error and the
    // list goes on; sent in its body, it would end the list where the servers compile it.
    if (in_begin_ && list_mode_ == kGL_COMPILE_AND_EXECUTE)
      return refuser_.raise(kGL_INVALID_OPERATION);
    packer_.flush();
    router_.record_into(nullptr);
    recording_ = nullptr;
    // A primitive in it that GL refuses (route_block) makes the list run in full everywhere.
    if (stripper_.refused_inside_begin(cur_list_->body))
      cur_list_->items.push_back(ListItem{ListItem::kUnknown, {}, {}, 0});
    cur_list_->stripped = stripper_.strip(cur_list_->body, &stripped_name);
    GLuint list = cur_list_name_;
    cur_list_ = nullptr;
    if (list_mode_ == kGL_COMPILE_AND_EXECUTE) call_list(list);
  }

  // The window box of a list's geometry when called now; the list's matrix operations are
  // applied to the tracked matrices, as calling it applies them on the servers.
  void list_bounds(GLuint list, int depth, WindowBox* wb) {
    auto it = g_->lists_.find(list);
    if (it == g_->lists_.end() || depth > 64) return;
    const ListRecord& r = it->second;
    for (const ListItem& item : r.items) {
      switch (item.kind) {
        case ListItem::kBox:
          wb->add(bounds_unknowable() ? override_box() : window_box(item.box));
          break;
        case ListItem::kUnknown:
          wb->add(override_box());
          break;
        case ListItem::kCall:
          list_bounds(item.value, depth + 1, wb);
          break;
        case ListItem::kCallMany:
          if (item.value < r.many_calls.size() && cur_->list_base_known) {
            // The base as the call starts, as Mesa takes it, though the lists may change it.
            GLuint base = cur_->list_base;
            for (GLuint offset : r.many_calls[item.value]) {
              GLuint name = base + offset;
              called_many_.push_back(name);
              list_bounds(name, depth + 1, wb);
            }
          } else {
            called_unknown_ = true;
            wb->add(override_box());
            forget_what_lists_change();
          }
          break;
        case ListItem::kState:
          if (item.value < r.ops.size()) apply_state(r.ops[item.value]);
          break;
        case ListItem::kViewport:
          std::memcpy(cur_->viewport, item.rect, sizeof item.rect);
          break;
        case ListItem::kScissor:
          std::memcpy(cur_->scissor, item.rect, sizeof item.rect);
          break;
        default:
          apply_matrix_op(cur_->matrices, item.kind, item.matrix, item.value);
      }
    }
  }

  // Sends list `list` (and what it calls and binds) to server `s`, in full or stripped.
  void ensure_list(int s, GLuint list, bool full, int depth = 0) {
    auto it = g_->lists_.find(list);
    if (it == g_->lists_.end() || depth > 64) return;
    ListRecord& r = it->second;
    auto& have = full ? g_->list_have_[std::size_t(s)] : g_->stripped_have_[std::size_t(s)];
    auto& keys =
        full ? g_->list_rects_key_[std::size_t(s)] : g_->stripped_rects_key_[std::size_t(s)];
    for (GLuint child : r.lists) ensure_list(s, child, full, depth + 1);
    std::uint64_t key = r.window_rects ? window_rects_key() : 0;
    if (have[list] == r.version && (!r.window_rects || keys[list] == key)) return;
    have[list] = r.version;
    keys[list] = key;
    if (full)
      for (GLuint tex : r.textures) ensure_texture(s, tex);
    GLuint name = full ? list : stripped_name(list);
    const std::vector<std::byte>& body = full ? r.body : r.stripped;
    Traffic t = full ? Traffic::kList : Traffic::kState;
    emit_to(s, t, [&](packer::Packer& p) { packer::pack_glNewList(p, name, kGL_COMPILE); });
    if (r.window_rects)
      router_.append(s, rects_for_server(s, body), t);
    else
      router_.append(s, body, t);
    emit_to(s, t, [&](packer::Packer& p) { packer::pack_glEndList(p); });
  }

  // A list called between glBegin and glEnd adds to the primitive (its vertices, or GL's
  // error when it holds what is not allowed there): the call stays in the primitive's
  // block, which then goes to every tile, and every list is defined in full before it (the
  // block is still in the packer, so the definitions go ahead of its glBegin).
  template <class F>
  void call_inside_primitive(F&& call) {
    for (std::size_t s = 0; s < links_.size(); ++s) {
      for (auto& [name, r] : g_->lists_) ensure_list(int(s), name, true);
      ensure_bound_objects(int(s));
    }
    prim_unknown_ = true;
    call();
  }

  void call_list(GLuint list) {
    if (g_->lists_define_images_) g_->levels_.forget_all();
    if (recording_) {
      // Called inside a primitive, the list's vertices are the primitive's: not bounded here.
      if (in_begin_) prim_unknown_ = true;
      cur_list_->items.push_back(ListItem{ListItem::kCall, {}, {}, list});
      cur_list_->lists.insert(list);
      next_.glCallList(list);
      return;
    }
    if (in_begin_) return call_inside_primitive([&] { next_.glCallList(list); });
    flush_state();
    place_raster_positions();
    called_many_.clear();
    called_unknown_ = false;
    WindowBox wb;
    if (cur_->bbox_set) {
      wb = window_box(cur_->bbox);
      WindowBox ignored;
      list_bounds(list, 0, &ignored);  // for its matrix operations
    } else {
      list_bounds(list, 0, &wb);
    }
    std::vector<bool> dest = destinations(wb);
    for (std::size_t s = 0; s < links_.size(); ++s) {
      bool full = dest[s];
      ensure_list(int(s), list, full);
      // Lists it runs through glCallLists go in full: those names are not rewritten in the
      // stripped form, so a server the geometry misses draws it clipped away.
      for (GLuint l : called_many_) ensure_list(int(s), l, true);
      if (called_unknown_)
        for (auto& [name, r] : g_->lists_) ensure_list(int(s), name, true);
      if (full) ensure_bound_objects(int(s));
      GLuint name = full ? list : stripped_name(list);
      emit_to(int(s), full ? Traffic::kGeometry : Traffic::kState,
              [&](packer::Packer& p) { packer::pack_glCallList(p, name); });
    }
  }

  void call_lists(GLsizei n, GLenum type, const void* lists) {
    if (g_->lists_define_images_) g_->levels_.forget_all();
    if (recording_) {
      if (in_begin_) prim_unknown_ = true;
      // GL copies the names into the list; the base is added when the list runs.
      std::vector<GLuint> offsets;
      unsigned index = ListItem::kUnknownCalls;
      if (decode_list_offsets(n, type, lists, &offsets)) {
        index = unsigned(cur_list_->many_calls.size());
        cur_list_->many_calls.push_back(std::move(offsets));
      }
      cur_list_->items.push_back(ListItem{ListItem::kCallMany, {}, {}, index});
      next_.glCallLists(n, type, lists);
      return;
    }
    if (in_begin_) return call_inside_primitive([&] { next_.glCallLists(n, type, lists); });
    place_raster_positions();
    // What the lists change (matrices, the state answered here) as they run, in order.
    std::vector<GLuint> names;
    if (decode_lists(n, type, lists, &names)) {
      WindowBox ignored;
      for (GLuint l : names) list_bounds(l, 0, &ignored);
    } else {
      forget_what_lists_change();
    }
    // Which lists run depends on glListBase and the type's decoding: every server gets all
    // lists there are, and the call.
    flush_state();
    for (std::size_t s = 0; s < links_.size(); ++s) {
      for (auto& [name, r] : g_->lists_) ensure_list(int(s), name, true);
      ensure_bound_objects(int(s));
    }
    next_.glCallLists(n, type, lists);
    route_all(Traffic::kGeometry);
  }

  // ---- pixels that cross tiles ----
  // Reads a window rectangle from every tile it touches into the program's memory, through
  // the pack state (each tile's part lands where it belongs in the program's image).
  void gather_read(GLint x, GLint y, GLsizei w, GLsizei h, GLenum format, GLenum type, void* p) {
    flush_state();
    double sx = scale_x(), sy = scale_y();
    if (sx != 1.0 || sy != 1.0) return scaled_read(x, y, w, h, format, type, p, sx, sy);
    pixels::PixelStore saved = pixels_.pack;
    GLint row = saved.row_length > 0 ? saved.row_length : w;
    Rect want{x, y, w, h};
    for (std::size_t s = 0; s < links_.size(); ++s) {
      const Tile& t = layout_.tiles()[s];
      Rect part = want.intersect(t.gl);
      if (part.empty()) continue;
      pixels_.pack = saved;
      pixels_.pack.row_length = row;
      pixels_.pack.skip_pixels = saved.skip_pixels + (part.x - x);
      pixels_.pack.skip_rows = saved.skip_rows + (part.y - y);
      sync_server_ = int(s);
      router_.to_one(int(s), Traffic::kState);
      inner_read_pixels_(part.x - t.gl.x, part.y - t.gl.y, part.width, part.height, format, type,
                         p);
      packer_.flush();
      router_.to_all(Traffic::kState);
    }
    pixels_.pack = saved;
    sync_server_ = 0;
  }

  // The mural is larger or smaller than the window: the window's pixel (i, j) is the mural
  // pixel under its centre, so the program reads back the wall at its own size.
  void scaled_read(GLint x, GLint y, GLsizei w, GLsizei h, GLenum format, GLenum type, void* p,
                   double sx, double sy) {
    std::optional<pixels::PixelGroup> g = pixels::pixel_group(format, type);
    std::optional<std::uint64_t> one = pixels::tight_bytes(format, type, 1, 1, 1);
    std::optional<std::uint64_t> all = pixels::tight_bytes(format, type, w, h, 1);
    int keep_w = app_w_, keep_h = app_h_;
    if (!g || !one || !all || *one == 0 || type == 0x1A00 /* GL_BITMAP */) {
      log_warn_once("glReadPixels of a scaled mural in this format reads mural pixels 1:1");
      app_w_ = layout_.mural_width();
      app_h_ = layout_.mural_height();
      gather_read(x, y, w, h, format, type, p);
      app_w_ = keep_w;
      app_h_ = keep_h;
      return;
    }
    auto map = [](int i, double scale) { return int(std::floor((i + 0.5) * scale)); };
    int mx0 = map(x, sx), my0 = map(y, sy);
    int mx1 = map(x + w - 1, sx) + 1, my1 = map(y + h - 1, sy) + 1;
    GLsizei mw = mx1 - mx0, mh = my1 - my0;
    std::size_t px = std::size_t(*one);
    std::vector<unsigned char> mural(std::size_t(mw) * std::size_t(mh) * px);
    std::vector<unsigned char> window(static_cast<std::size_t>(*all));
    pixels::PixelStore saved = pixels_.pack;
    pixels_.pack = pixels::kTight;
    // Read the mural rectangle 1:1 (the tiles' own coordinates).
    app_w_ = layout_.mural_width();
    app_h_ = layout_.mural_height();
    gather_read(mx0, my0, mw, mh, format, type, mural.data());
    app_w_ = keep_w;
    app_h_ = keep_h;
    pixels_.pack = saved;
    // Rows of the tight images are whole pixels (alignment 1).
    for (GLsizei j = 0; j < h; ++j) {
      int mj = map(y + j, sy) - my0;
      for (GLsizei i = 0; i < w; ++i) {
        int mi = map(x + i, sx) - mx0;
        std::memcpy(&window[(std::size_t(j) * std::size_t(w) + std::size_t(i)) * px],
                    &mural[(std::size_t(mj) * std::size_t(mw) + std::size_t(mi)) * px], px);
      }
    }
    pixels::scatter(*g, pixels_.pack, w, h, 1, 2, window.data(), p);
  }

  bool window_readable() const {
    return cur_ && cur_->read_fbo == 0 && pixels_.pack_buffer == 0;
  }

  void read_pixels(GLint x, GLint y, GLsizei w, GLsizei h, GLenum format, GLenum type, void* p) {
    if (cur_ && cur_->read_fbo == 0 && pixels_.pack_buffer != 0 && w > 0 && h > 0 &&
        read_into_pack_buffer(x, y, w, h, format, type, reinterpret_cast<std::uintptr_t>(p)))
      return;
    if (!window_readable() || w <= 0 || h <= 0)
      return next_.glReadPixels(x, y, w, h, format, type, p);
    gather_read(x, y, w, h, format, type, p);
  }

  // The window read into a pixel pack buffer: each tile holds only its part, and any server
  // may use the buffer next (a map reads server 0's copy, a texture upload reads each
  // tile's), so the parts are gathered here and the image's bytes go to every server's
  // buffer. The bytes the pack state skips keep their values: the span is read first.
  // False when GL will refuse the read (the buffer too small, a format unknown here): the
  // servers' glReadPixels then raises GL's error.
  bool read_into_pack_buffer(GLint x, GLint y, GLsizei w, GLsizei h, GLenum format, GLenum type,
                             std::uintptr_t offset) {
    constexpr GLenum kPIXEL_PACK_BUFFER = 0x88EB, kBUFFER_SIZE = 0x8764;
    std::optional<pixels::PixelGroup> g = pixels::pixel_group(format, type);
    if (!g) return false;
    pixels::Layout l = pixels::layout(*g, pixels_.pack, w, h, 1, 2);
    if (l.extent == 0 || l.extent >= codec::kTooBig) return false;
    GLint64 size = -1;
    next_.glGetBufferParameteri64v(kPIXEL_PACK_BUFFER, kBUFFER_SIZE, &size);
    if (size < 0 || offset > std::uint64_t(size) || l.extent > std::uint64_t(size) - offset)
      return false;
    std::vector<unsigned char> span(static_cast<std::size_t>(l.extent));
    next_.glGetBufferSubData(kPIXEL_PACK_BUFFER, GLintptr(offset), GLsizeiptr(span.size()),
                             span.data());
    GLuint buffer = pixels_.pack_buffer;
    pixels_.pack_buffer = 0;
    gather_read(x, y, w, h, format, type, span.data());
    pixels_.pack_buffer = buffer;
    next_.glBufferSubData(kPIXEL_PACK_BUFFER, GLintptr(offset), GLsizeiptr(span.size()),
                          span.data());
    route_all(Traffic::kState);
    return true;
  }

  // The window's pixels as tight RGBA floats (or depth), gathered.
  std::vector<float> gather_tight(GLint x, GLint y, GLsizei w, GLsizei h, GLenum format) {
    int comps = format == kGL_RGBA ? 4 : 1;
    std::vector<float> data(std::size_t(w) * std::size_t(h) * std::size_t(comps));
    pixels::PixelStore saved = pixels_.pack;
    pixels_.pack = pixels::kTight;
    pixels_.pack.alignment = 4;
    gather_read(x, y, w, h, format, kGL_FLOAT, data.data());
    pixels_.pack = saved;
    return data;
  }

  template <class F>
  void with_tight_unpack(F&& f) {
    pixels::PixelStore saved = pixels_.unpack;
    GLuint saved_buffer = pixels_.unpack_buffer;
    pixels_.unpack = pixels::kTight;
    pixels_.unpack.alignment = 4;
    pixels_.unpack_buffer = 0;
    f();
    pixels_.unpack = saved;
    pixels_.unpack_buffer = saved_buffer;
  }

  static bool depth_format(GLenum ifmt) {
    return ifmt == 0x1902 || ifmt == 0x81A5 || ifmt == 0x81A6 || ifmt == 0x81A7 || ifmt == 0x8CAC ||
           depth_stencil_format(ifmt);
  }
  // GL_DEPTH_STENCIL, GL_DEPTH24_STENCIL8, GL_DEPTH32F_STENCIL8: a sub-image of them must be
  // given as depth and stencil together.
  static bool depth_stencil_format(GLenum ifmt) {
    return ifmt == 0x84F9 || ifmt == 0x88F0 || ifmt == 0x8CAD;
  }

  // The copy itself goes to every server first, for the level's allocation in its internal
  // format and for GL's checks (the program may expect its errors); the gathered pixels then
  // replace what each server copied from its own tile. A copy GL refused must not be
  // followed by them: they would fail too, later, and the program would see that error
  // instead (or after) the copy's. So server 0's error is asked before and after the copy,
  // and kept here for the program's next glGetError.
  template <class Copy>
  void copy_tex_level(GLenum tg, GLenum ifmt, GLint x, GLint y, GLsizei w, GLsizei h, Copy&& copy,
                      bool one_d, GLint l, GLint b) {
    flush_state();
    if (GLuint name = is_proxy(tg) ? 0 : bound_texture(base_target(tg)))
      ensure_texture_everywhere(name);
    ContextState& c = cs();
    GLenum before = next_.glGetError();
    if (!c.pending_error) c.pending_error = before;
    copy();
    flush_state();
    GLenum refused = next_.glGetError();
    if (refused) {
      if (!c.pending_error) c.pending_error = refused;
      return;
    }
    upload_gathered(tg, l, {-b, -b, 0}, one_d ? 1 : 2, ifmt, x, y, w, h);
  }

  // The window's pixels (x, y, w, h), gathered from the tiles, into level `l` at `offset`
  // as a glTexSubImage of `dims` dimensions, in the form the level's internal format `ifmt`
  // takes (colour, depth, or depth and stencil; 0 when not known here: colour).
  void upload_gathered(GLenum tg, GLint l, std::array<GLint, 3> offset, int dims, GLenum ifmt,
                       GLint x, GLint y, GLsizei w, GLsizei h) {
    GLenum format = depth_format(ifmt) ? 0x1902 : kGL_RGBA, type = kGL_FLOAT;
    std::vector<float> data;
    if (depth_stencil_format(ifmt)) {
      format = 0x84F9;  // GL_DEPTH_STENCIL
      type = 0x84FA;    // GL_UNSIGNED_INT_24_8: one 32-bit word a pixel, as a float is
      data.resize(std::size_t(w) * std::size_t(h));
      pixels::PixelStore saved = pixels_.pack;
      pixels_.pack = pixels::kTight;
      pixels_.pack.alignment = 4;
      gather_read(x, y, w, h, format, type, data.data());
      pixels_.pack = saved;
    } else {
      data = gather_tight(x, y, w, h, format);
    }
    auto [xo, yo, zo] = offset;
    with_tight_unpack([&] {
      if (dims == 1)
        table.glTexSubImage1D(tg, l, xo, w, format, type, data.data());
      else if (dims == 2)
        table.glTexSubImage2D(tg, l, xo, yo, w, h, format, type, data.data());
      else
        table.glTexSubImage3D(tg, l, xo, yo, zo, w, h, 1, format, type, data.data());
    });
  }

  // The internal format of a level of the bound texture, or 0 when it is not known here.
  GLenum level_format(GLenum tg, GLint l) const {
    return g_->levels_.internal_format(bound_texture(base_target(tg)), tg, l);
  }

  void copy_tex_image(GLenum tg, GLint l, GLenum ifmt, GLint x, GLint y, GLsizei w, GLsizei h,
                      GLint b) {
    if (!window_readable() || recording_ || w <= 0 || h <= 0)
      return next_.glCopyTexImage2D(tg, l, ifmt, x, y, w, h, b);
    copy_tex_level(
        tg, ifmt, x, y, w, h, [&] { next_.glCopyTexImage2D(tg, l, ifmt, x, y, w, h, b); }, false, l,
        b);
  }

  void copy_tex_sub_image(GLenum tg, GLint l, GLint xo, GLint yo, GLint x, GLint y, GLsizei w,
                          GLsizei h) {
    if (!window_readable() || recording_)
      return next_.glCopyTexSubImage2D(tg, l, xo, yo, x, y, w, h);
    upload_gathered(tg, l, {xo, yo, 0}, 2, level_format(tg, l), x, y, w, h);
  }

  void copy_pixels(GLint x, GLint y, GLsizei w, GLsizei h, GLenum type) {
    // Gathered from every tile, then drawn back at the raster position on every tile: the
    // fragments go through the same tests as a copy's would.
    GLenum format = type == kGL_COLOR ? kGL_RGBA : type == 0x1801 ? 0x1902 : 0x1901;
    if (!window_readable() || recording_ ||
        (type != kGL_COLOR && type != 0x1801 && type != 0x1802) || w <= 0 || h <= 0) {
      flush_state();
      place_raster_positions();
      next_.glCopyPixels(x, y, w, h, type);
      if (!recording_) route_all(Traffic::kGeometry);
      return;
    }
    std::vector<float> data = gather_tight(x, y, w, h, format);
    with_tight_unpack([&] { table.glDrawPixels(w, h, format, kGL_FLOAT, data.data()); });
  }

  void copy_tex_sub_image_3d(GLenum tg, GLint l, GLint xo, GLint yo, GLint zo, GLint x, GLint y,
                             GLsizei w, GLsizei h) {
    if (!window_readable() || recording_)
      return next_.glCopyTexSubImage3D(tg, l, xo, yo, zo, x, y, w, h);
    upload_gathered(tg, l, {xo, yo, zo}, 3, level_format(tg, l), x, y, w, h);
  }

  void copy_tex_1d(bool sub, GLenum tg, GLint l, GLenum ifmt, GLint xo, GLint x, GLint y, GLsizei w,
                   GLint b) {
    if (!window_readable() || recording_ || w <= 0) {
      if (sub) return next_.glCopyTexSubImage1D(tg, l, xo, x, y, w);
      return next_.glCopyTexImage1D(tg, l, ifmt, x, y, w, b);
    }
    if (!sub) {
      copy_tex_level(
          tg, ifmt, x, y, w, 1, [&] { next_.glCopyTexImage1D(tg, l, ifmt, x, y, w, b); }, true, l,
          b);
      return;
    }
    upload_gathered(tg, l, {xo, 0, 0}, 1, level_format(tg, l), x, y, w, 1);
  }

  void install_pixels() {
    inner_read_pixels_ = sync_inner_read_pixels();
    DispatchTable& t = table;
    t.glReadPixels = {[](void* s, GLint x, GLint y, GLsizei w, GLsizei h, GLenum f, GLenum ty,
                         void* p) { self(s)->read_pixels(x, y, w, h, f, ty, p); },
                      this};
    t.glCopyTexSubImage3D = {
        [](void* s, GLenum tg, GLint l, GLint xo, GLint yo, GLint zo, GLint x, GLint y, GLsizei w,
           GLsizei h) { self(s)->copy_tex_sub_image_3d(tg, l, xo, yo, zo, x, y, w, h); },
        this};
    t.glCopyTexSubImage1D = {
        [](void* s, GLenum tg, GLint l, GLint xo, GLint x, GLint y, GLsizei w) {
          self(s)->copy_tex_1d(true, tg, l, 0, xo, x, y, w, 0);
        },
        this};
    t.glCopyTexImage1D = {
        [](void* s, GLenum tg, GLint l, GLenum ifmt, GLint x, GLint y, GLsizei w, GLint b) {
          self(s)->image_refused(tg, l, ifmt, 0, true);
          self(s)->copy_tex_1d(false, tg, l, ifmt, 0, x, y, w, b);
        },
        this};
    t.glCopyPixels = {[](void* s, GLint x, GLint y, GLsizei w, GLsizei h, GLenum type) {
                        self(s)->copy_pixels(x, y, w, h, type);
                      },
                      this};
  }

  // glReadPixels as the pixel code implements it, without the sync wrapper's routing (the
  // gather routes each part itself).
  decltype(DispatchTable::glReadPixels) sync_inner_read_pixels() {
    auto* e = static_cast<SyncWrapper::Entry*>(next_.glReadPixels.self);
    return {reinterpret_cast<decltype(DispatchTable::glReadPixels)::Fn>(e->inner.fn),
            e->inner.self};
  }

  // ---- frames, contexts and windows ----
  struct Context {
    GLuint visual = 0;
    ContextState state;
    bool release_none = false;      // GLX_CONTEXT_RELEASE_BEHAVIOR_NONE_ARB: no flush when let go
    std::vector<std::byte> parked;  // queued, not flushed, while it was not bound (park_queued)
    std::shared_ptr<ShareGroup> group;
  };

  struct AppWindow {
    GLuint id = 0;
    int width = 0, height = 0;
  };

  GLXContext create_context(const pack::FbConfig& config, GLXContext share, int major, int minor,
                            int profile) override {
    const bool es = es_profile(profile);
    if (es ? !pack::server_makes_es(info_, major, minor)
           : !pack::server_makes(info_, major, minor, core_profile(major, minor, profile)))
      return nullptr;
    GLuint id = ++next_ctx_;
    auto shared = share ? contexts_.find(ctx_id(share)) : contexts_.end();
    contexts_[id].group = shared != contexts_.end() && shared->second.group
                              ? shared->second.group
                              : std::make_shared<ShareGroup>(links_.size());
    contexts_[id].visual = config.visual_bits();
    // A core profile or ES has no fixed-function caps: those queries are the server's to
    // refuse; both refuse some objects of names they did not make (names_.core).
    contexts_[id].state.compat = !es && !core_profile(major, minor, profile);
    contexts_[id].state.es = es;
    contexts_[id].release_none = releases_without_flush(profile);
    flush_state();
    packer::pack_crCreateContext(packer_, id, ctx_id(share), config.visual_bits(), major, minor,
                                 profile);
    flush_state();
    return reinterpret_cast<GLXContext>(static_cast<std::uintptr_t>(id));
  }

  void destroy_context(GLXContext c) override {
    // What a context let go of unflushed still queued goes with it, as GL's would.
    if (auto it = contexts_.find(ctx_id(c)); it != contexts_.end() && it->first != current_ctx_)
      it->second.parked.clear();
    flush_state();
    packer::pack_crDestroyContext(packer_, ctx_id(c));
    flush_state();
  }

  void released(GLXContext old) override {
    auto it = contexts_.find(ctx_id(old));
    if (it != contexts_.end() && it->second.release_none) return;
    flush_state();
    router_.flush_all();
  }

  AppWindow& window_for(Display* d, GLXDrawable drawable, GLuint visual, bool measure = true) {
    visual = server_visual(drawable, visual);
    AppWindow& w = windows_[drawable];
    if (!measure && w.id) return w;
    int width = 0, height = 0;
    drawable_size(d, drawable, &width, &height);
    if (layout_.follows_window() && width > 0 && height > 0 &&
        (width != layout_.mural_width() || height != layout_.mural_height())) {
      layout_.fit(width, height);
      refit_windows();
    }
    if (!w.id) {
      w.id = ++next_window_;
      flush_state();
      for (std::size_t s = 0; s < links_.size(); ++s) {
        const Tile& t = layout_.tiles()[s];
        emit_to(int(s), Traffic::kState, [&](packer::Packer& p) {
          packer::pack_crWindowCreate(p, w.id, visual, t.width, t.height);
          packer::pack_crWindowTile(p, w.id, GLint(s), t.x, t.y, t.width, t.height);
        });
      }
    }
    w.width = width;
    w.height = height;
    return w;
  }

  // A grid of tiles follows the window: the servers' windows take the new tile sizes.
  void refit_windows() {
    flush_state();
    for (auto& [drawable, w] : windows_) {
      if (!w.id) continue;
      for (std::size_t s = 0; s < links_.size(); ++s) {
        const Tile& t = layout_.tiles()[s];
        emit_to(int(s), Traffic::kState, [&](packer::Packer& p) {
          packer::pack_crWindowSize(p, w.id, t.width, t.height);
          packer::pack_crWindowTile(p, w.id, GLint(s), t.x, t.y, t.width, t.height);
        });
      }
    }
  }

  void make_current_on_wire(Display* d, GLXDrawable draw, GLXDrawable read, GLXContext c) override {
    bind_on_wire(d, draw, read, c, true);
  }

  // Binds `c` to `draw` and `read` on every server. `measure`: the windows' sizes are asked of
  // X (a make-current); else the last known ones are kept (another thread's turn).
  void bind_on_wire(Display* d, GLXDrawable draw, GLXDrawable read, GLXContext c, bool measure) {
    // GLX_ARB_context_flush_control: a context let go of without a flush keeps its queue.
    auto old = contexts_.find(current_ctx_);
    if (old != contexts_.end() && old->second.release_none && ctx_id(c) != current_ctx_)
      park_queued();
    else
      flush_state();
    if (!c) {
      packer::pack_crMakeCurrent(packer_, 0, 0, 0);
      flush_state();
      unbind();
      return;
    }
    Context& ctx = contexts_[ctx_id(c)];
    if (!ctx.group) ctx.group = std::make_shared<ShareGroup>(links_.size());
    g_ = ctx.group.get();
    names_.counters = &g_->names;
    if (!draw) {
      // Surfaceless (EGL_KHR_surfaceless_context): window 0 on every server, which binds it
      // to a stand-in; the viewport and scissor wait for the first window.
      packer::pack_crMakeCurrent(packer_, 0, 0, ctx_id(c));
      flush_state();
      cur_ = &ctx.state;
      current_ctx_ = ctx_id(c);
      names_.core = !ctx.state.compat;
      arrays_.upload_client_draws(ctx.state.es);
      unpark_queued(ctx);
      return;
    }
    AppWindow& w = window_for(d, draw, ctx.visual, measure);
    GLuint r = read == draw ? w.id : window_for(d, read, ctx.visual, measure).id;
    packer::pack_crMakeCurrent(packer_, w.id, r, ctx_id(c));
    flush_state();
    cur_ = &ctx.state;
    current_ctx_ = ctx_id(c);
    names_.core = !ctx.state.compat;
    // OpenGL ES has no glBegin/glEnd to expand client-array draws into: they go to every
    // server as scratch buffer objects of the range they read, drawn by GL's array path.
    arrays_.upload_client_draws(ctx.state.es);
    bool resized = w.width != app_w_ || w.height != app_h_;
    app_w_ = w.width;
    app_h_ = w.height;
    if (!ctx.state.started) {
      // GL's first make-current sets the viewport and scissor to the window; the servers'
      // windows are tiles, so theirs must be set for them.
      ctx.state.started = true;
      GLint v[4] = {0, 0, app_w_, app_h_};
      std::memcpy(ctx.state.viewport, v, sizeof v);
      std::memcpy(ctx.state.scissor, v, sizeof v);
      emit_viewports();
    } else if (resized) {
      emit_viewports();
    }
    unpark_queued(ctx);
  }

  // No context is current (on the wire, for the calling thread).
  void unbind() {
    cur_ = &no_context_;
    current_ctx_ = 0;
    names_.core = false;
    g_ = no_group_.get();
    names_.counters = &g_->names;
  }

  // ---- threads (thread_turns.h) ----
  struct ThreadBinding {
    Display* dpy = nullptr;
    GLXDrawable draw = 0, read = 0;
    GLXContext ctx = nullptr;
  };

  // The commands the current context queued and nobody flushed go aside with the context,
  // for when it is bound again: another context's reads must not see them (GL sends a
  // context's commands when it flushes, and a thread's turn is no flush).
  void park_queued() {
    auto it = contexts_.find(current_ctx_);
    if (it == contexts_.end()) return flush_state();
    std::vector<std::byte>& parked = it->second.parked;
    std::vector<std::byte> held = router_.take_held();
    parked.insert(parked.end(), held.begin(), held.end());
    if (packer_.empty()) return;
    std::vector<std::byte>* outer = router_.recording_target();
    router_.record_into(&parked);
    packer_.flush();
    router_.record_into(outer);
  }
  // Just bound on every server: what the context queued before is queued again, still to be
  // taken back if it is let go of unflushed.
  void unpark_queued(Context& ctx) {
    if (!ctx.parked.empty()) router_.hold(std::exchange(ctx.parked, {}));
  }

  void switch_threads(std::uintptr_t from, std::uintptr_t to) override {
    if (from) thread_bindings_[from] = {cur_dpy_, cur_draw_, cur_read_, cur_ctx_};
    park_queued();
    auto it = thread_bindings_.find(to);
    ThreadBinding b = it == thread_bindings_.end() ? ThreadBinding{} : it->second;
    cur_dpy_ = b.dpy;
    cur_draw_ = b.draw;
    cur_read_ = b.read;
    cur_ctx_ = b.ctx;
    if (!b.ctx) return unbind();  // a thread with no context makes GLX calls only
    bind_on_wire(b.dpy, b.draw, b.read, b.ctx, false);
  }
  bool keeps_turn() const override {
    return in_begin_ || cur_list_ != nullptr;
  }

  void swap(Display* d, GLXDrawable drawable) override {
    AppWindow& w = window_for(d, drawable, configs_.richest().visual_bits());
    if (w.width != app_w_ || w.height != app_h_) {
      app_w_ = w.width;
      app_h_ = w.height;
      emit_viewports();  // the mural follows the window's new size
    }
    flush_state();
    packer::pack_crSwapBuffers(packer_, w.id, 0);
    flush_state();
    ++frames_;
    if (!pipelined_) {
      finish();
      return show(d, drawable, w);
    }
    // Up to frames_ahead swaps may be in flight: each swap asks every server for a finish
    // reply, and the oldest is waited for once there are more.
    std::uint64_t id = next_request_id();
    packer::pack_glFinish(packer_, id);
    flush_state();
    router_.flush_all();
    for (auto& p : pending_finish_) p.push_back(id);
    in_flight_.push_back(id);
    while (in_flight_.size() > std::size_t(std::max(0, options_.frames_ahead))) {
      std::uint64_t oldest = in_flight_.front();
      in_flight_.erase(in_flight_.begin());
      for (std::size_t s = 0; s < links_.size(); ++s) {
        auto& p = pending_finish_[s];
        auto it = std::find(p.begin(), p.end(), oldest);
        if (it == p.end()) continue;  // already seen while waiting for something else
        p.erase(it);
        std::span<const std::byte> ignored;
        wait(int(s), oldest, "glXSwapBuffers", &ignored);
      }
    }
    show(d, drawable, w);
  }

  // The frame just swapped: every tile's part, read back, assembled and put into the
  // program's window (scaled to it when the mural does not follow it).
  void show(Display* d, GLXDrawable drawable, const AppWindow& w) {
    if (is_pbuffer(drawable) || !show_.due()) return;
    read_mural(w);
    show_.put(d ? DisplayString(d) : nullptr, std::uint32_t(drawable), mural_.rgba(),
              mural_.width(), mural_.height(), w.width, w.height);
  }

  // A GLX pixmap's picture: its servers' windows are swapped (each single-buffered, so the
  // swap keeps its one buffer as the picture), and the mural is scaled to the pixmap.
  void put_pixmap(Display* d, GLXDrawable drawable, const pack::GlxDrawables::Pixmap& px) override {
    auto it = windows_.find(drawable);
    if (it == windows_.end() || !it->second.id) return;
    flush_state();
    packer::pack_crSwapBuffers(packer_, it->second.id, 0);
    flush_state();
    read_mural(it->second);
    pixmaps_.put_pixmap(d ? DisplayString(d) : nullptr, std::uint32_t(px.x), mural_.rgba(),
                        mural_.width(), mural_.height(), px.width, px.height);
  }

  // Every tile's part of window `w`'s last swapped picture, read back into mural_.
  void read_mural(const AppWindow& w) {
    const std::vector<Tile>& tiles = layout_.tiles();
    const std::uint64_t id = next_request_id();
    flush_state();
    for (std::size_t s = 0; s < links_.size(); ++s) {
      const Tile& t = tiles[s];
      if (t.width < 1 || t.height < 1) continue;
      emit_to(int(s), Traffic::kState, [&](packer::Packer& p) {
        packer::pack_crReadFrame(p, id, w.id, t.width, t.height, nullptr);
      });
    }
    router_.flush_all();
    mural_.reset(layout_.mural_width(), layout_.mural_height());
    for (std::size_t s = 0; s < links_.size(); ++s) {
      const Tile& t = tiles[s];
      if (t.width < 1 || t.height < 1) continue;
      std::span<const std::byte> payload;
      if (!wait(int(s), id, "crReadFrame", &payload)) continue;
      packer::ReplyReader rr(payload, "crReadFrame");
      GLint ok = 0;
      rr.result(ok);
      tile_frame_.assign(std::size_t(t.width) * std::size_t(t.height) * 4, 0);
      rr.output(tile_frame_.data(), tile_frame_.size());
      if (ok) mural_.place(t, tile_frame_.data());
    }
  }

  const net::ServerInfo& server_info() const override {
    return info_;
  }
  bool makes_es() const override {
    return pack::server_makes_es(info_, 2, 0);
  }

  void drawable_destroyed(GLXDrawable drawable) override {
    auto it = windows_.find(drawable);
    if (it == windows_.end()) return;
    const GLuint id = it->second.id;
    windows_.erase(it);
    if (!id) return;
    flush_state();
    packer::pack_crWindowDestroy(packer_, id);
    flush_state();
  }

  void finish() override {
    flush_state();
    std::uint64_t id = next_request_id();
    packer::pack_glFinish(packer_, id);
    flush_state();
    router_.flush_all();
    for (std::size_t s = 0; s < links_.size(); ++s) {
      std::span<const std::byte> ignored;
      wait(int(s), id, "glFinish", &ignored);
    }
  }

  void install_frames() {
    table.glFinish = {[](void* s) { self(s)->finish(); }, this};
    table.glFlush = {[](void* s) {
                       self(s)->flush_state();
                       packer::pack_glFlush(self(s)->packer_);
                       self(s)->flush_state();
                       self(s)->router_.flush_all();
                     },
                     this};
    // Barriers and semaphores order the streams of many programs on every server: they go
    // to all and leave at once.
#define TS_CR_SYNC1(name)                       \
  table.name = {[](void* s, GLuint a) {         \
                  self(s)->flush_state();       \
                  self(s)->next_.name(a);       \
                  self(s)->flush_state();       \
                  self(s)->router_.flush_all(); \
                },                              \
                this};
#define TS_CR_SYNC2(name)                         \
  table.name = {[](void* s, GLuint a, GLuint b) { \
                  self(s)->flush_state();         \
                  self(s)->next_.name(a, b);      \
                  self(s)->flush_state();         \
                  self(s)->router_.flush_all();   \
                },                                \
                this};
    table.glBarrierCreateCR = {
        [](void* s, GLuint name, GLuint count) { self(s)->barrier_create(name, count); }, this};
    TS_CR_SYNC1(glBarrierDestroyCR)
    TS_CR_SYNC1(glBarrierExecCR)
    TS_CR_SYNC2(glSemaphoreCreateCR)
    TS_CR_SYNC1(glSemaphoreDestroyCR)
    TS_CR_SYNC1(glSemaphorePCR)
    TS_CR_SYNC1(glSemaphoreVCR)
#undef TS_CR_SYNC1
#undef TS_CR_SYNC2
  }

  // Each rank reaches a barrier once per tile connection, so a server showing k of this
  // program's tiles needs count * k arrivals (0 stays 0: every client connected there).
  void barrier_create(GLuint name, GLuint count) {
    flush_state();
    if (recording_) {
      next_.glBarrierCreateCR(name, count);  // one list body for all servers: as it is
      return;
    }
    for (std::size_t s = 0; s < links_.size(); ++s) {
      GLuint n = layout_.barrier_count(s, count);
      emit_to(int(s), Traffic::kState,
              [&](packer::Packer& p) { packer::pack_glBarrierCreateCR(p, name, n); });
    }
    router_.flush_all();
  }

  void write_stats() {
    if (options_.stats_file.empty()) return;
    std::ofstream out(options_.stats_file);
    if (!out) {
      log_error("tilesort: cannot write stats_file '" + options_.stats_file + "'");
      return;
    }
    out << "{\"frames\": " << frames_ << ", \"tiles\": [";
    for (std::size_t s = 0; s < links_.size(); ++s) {
      const ServerLink& l = links_[s];
      const Tile& t = layout_.tiles()[s];
      out << (s ? ", " : "") << "{\"tile\": " << s << ", \"server\": " << t.server
          << ", \"address\": \"" << l.address << "\"";
      for (int k = 0; k < int(Traffic::kCount); ++k)
        out << ", \"" << traffic_name(Traffic(k)) << "_bytes\": " << l.bytes[k];
      out << "}";
    }
    out << "]}\n";
  }

  Layout layout_;
  std::vector<ServerLink> links_;
  std::vector<net::ServerInfo> infos_;
  Options options_;
  Router router_;
  packer::Packer packer_;
  OneServerSink one_sink_;
  packer::Packer one_;
  std::vector<net::Message> replies_;
  net::ServerInfo info_;
  std::vector<std::string> extensions_;
  std::vector<std::string> core_extensions_;
  std::vector<std::string> es_extensions_;
  std::size_t server_count_ = 0;
  bool grid_ = false, broadcast_ = false, pipelined_ = false;
  bool done_ = false;

  Refuser refuser_{"cannot be sent through the stream yet (see docs/wire-format.md)"};
  pack::ClientNames names_;
  pack::PixelState pixels_;
  pack::ClientArrays arrays_;
  SyncWrapper sync_;
  DispatchTable next_{};
  decltype(DispatchTable::glReadPixels) inner_read_pixels_{};
  Stripper stripper_;
  ForgetWrapper forgets_;
  std::map<GLenum, GLint> limits_;

  // Every server has glProgramUniform*: the offsets need not wait for glUseProgram.
  bool program_uniform_ = false;

  std::uint64_t request_id_ = 0;
  int sync_server_ = 0;
  bool sync_all_ = false;
  struct SyncScope {
    bool all;
    int server;
    std::vector<std::byte>* record;
  };
  std::vector<SyncScope> sync_stack_;

  // Immediate mode.
  bool in_begin_ = false;
  Box prim_box_;
  bool prim_unknown_ = false;
  std::vector<std::byte> block_;

  // Retained objects and what each server has of them: the current context's share group's.
  std::uint64_t seq_ = 0;
  std::shared_ptr<ShareGroup> no_group_;  // for calls with no context current
  ShareGroup* g_ = nullptr;
  struct Mapping {
    GLuint name;
    GLintptr offset;
    GLsizeiptr length;
  };
  std::map<GLenum, Mapping> mapped_;
  ListRecord* cur_list_ = nullptr;
  GLuint cur_list_name_ = 0;
  GLenum list_mode_ = kGL_COMPILE;
  std::vector<std::byte>* recording_ = nullptr;
  // The lists glCallLists inside the lists list_bounds went through ran, and whether some
  // could not be known (then every list is needed).
  std::vector<GLuint> called_many_;
  bool called_unknown_ = false;

  // Contexts, windows, frames.
  GLuint next_ctx_ = 0, next_window_ = 0;
  std::map<GLuint, Context> contexts_;
  ContextState no_context_;
  ContextState* cur_ = &no_context_;
  GLuint current_ctx_ = 0;  // the program's context id (0: none)
  SpuHost* host_ = nullptr;
  pack::RenderModeClient render_mode_;
  pack::BeginEndGuard begin_end_;
  DispatchTable below_guard_{};
  std::map<GLXDrawable, AppWindow> windows_;
  int app_w_ = 0, app_h_ = 0;
  std::uint64_t frames_ = 0;
  std::vector<std::vector<std::uint64_t>> pending_finish_;
  pack::WindowShow show_;
  pack::WindowShow pixmaps_{true, 0, "a GLX pixmap"};
  MuralImage mural_;
  std::vector<std::uint8_t> tile_frame_;
  std::vector<std::uint64_t> in_flight_;
  std::set<std::string> warned_;
  std::map<std::uintptr_t, ThreadBinding> thread_bindings_;  // of threads not having the turn
  ThreadTurns turns_;

 public:
  void set_host(SpuHost* host) {
    host_ = host;
    router_.on_lost(host);
  }

  void set_server_count(std::size_t n) {
    server_count_ = n;
  }
};

const OptionSpec kOptions[] = {
    {"servers", OptionType::kString, "",
     "the wall's servers, comma-separated addresses (tcp://HOST:PORT, unix:///PATH)"},
    {"tiles", OptionType::kString, "",
     "the tiles, SERVER:X,Y,WIDTH,HEIGHT separated by '/' (mural pixels, origin top-left), "
     "or grid:COLUMNSxROWS to split the program's window evenly whatever its size"},
    {"mural", OptionType::kString, "",
     "the mural's size WIDTHxHEIGHT (default: the tiles' extent)"},
    {"follow_window", OptionType::kBool, "false",
     "the tiles keep their share of the mural but the mural takes the program's window size "
     "(servers' windows follow it): the program's pixels are drawn 1:1, never scaled"},
    {"bucket", OptionType::kEnum, "test_all_tiles",
     "how geometry finds its tiles: broadcast (every tile), test_all_tiles, uniform_grid",
     "broadcast|test_all_tiles|uniform_grid"},
    {"swap", OptionType::kEnum, "sync",
     "sync: every swap waits until all servers have drawn the frame; pipelined: up to "
     "frames_ahead frames may be in flight",
     "sync|pipelined"},
    {"frames_ahead", OptionType::kInt, "1", "pipelined swaps: frames the program may run ahead"},
    {"secret_file", OptionType::kString, "", "file holding the shared secret (default: none)"},
    {"compress", OptionType::kEnum, "auto", "zstd: auto (only off this machine), on, off",
     "auto|on|off"},
    {"encrypt", OptionType::kEnum, "auto",
     "encrypted channel: auto (only off this machine, with a secret_file), on, off", "auto|on|off"},
    {"stats_file", OptionType::kString, "",
     "at exit, write the bytes sent to each tile by kind (state, geometry, texture, list, "
     "buffer) as JSON"},
    {"show", OptionType::kBool, "false",
     "after each swap, put the assembled wall into the program's own X window, scaled to it"},
    {"show_fps", OptionType::kInt, "0",
     "with show: at most this many frames a second (a swap sooner is not shown); 0: all"},
};

std::unique_ptr<Spu> create(const SpuArgs& args, std::string* error) {
  std::vector<std::string> servers = split(args.options.get_string("servers"), ',');
  if (servers.empty()) {
    *error =
        "option 'servers' is empty: give the wall's servers, e.g. "
        "servers=tcp://127.0.0.1:7000,tcp://127.0.0.1:7001";
    return nullptr;
  }
  Layout layout;
  if (!layout.parse(args.options.get_string("tiles"), args.options.get_string("mural"),
                    int(servers.size()), error)) {
    *error = "option 'tiles': " + *error;
    return nullptr;
  }
  if (args.options.get_bool("follow_window")) layout.follow_window();
  std::vector<ServerLink> links;
  std::vector<net::ServerInfo> infos;
  for (const Tile& t : layout.tiles()) {  // a grid's count is fixed, only sizes follow
    pack::ServerStream stream;
    const std::string& where = servers[std::size_t(t.server)];
    if (!pack::open_server_stream(where, args.options.get_string("secret_file"),
                                  args.options.get_string("compress"),
                                  args.options.get_string("encrypt"), "tilesort", &stream, error))
      return nullptr;
    if (!stream.has_server) {
      *error = "server '" + where + "': tilesort needs real servers (tcp:// or unix://)";
      return nullptr;
    }
    ServerLink l;
    l.address = where;
    l.conn = std::move(stream.conn);
    links.push_back(std::move(l));
    infos.push_back(std::move(stream.info));
  }
  Options o;
  o.bucket = args.options.get_string("bucket");
  o.swap = args.options.get_string("swap");
  o.frames_ahead = int(args.options.get_int("frames_ahead"));
  o.stats_file = args.options.get_string("stats_file");
  o.show = args.options.get_bool("show");
  long long fps = args.options.get_int("show_fps");
  if (fps < 0 || fps > pack::WindowShow::kMaxFps) {
    *error = "option 'show_fps' must be 0 (every swap) to " +
             std::to_string(pack::WindowShow::kMaxFps) + ", got " + std::to_string(fps);
    return nullptr;
  }
  o.show_fps = int(fps);
  if (o.frames_ahead < 0) {
    *error = "option 'frames_ahead' must be >= 0, got " + std::to_string(o.frames_ahead);
    return nullptr;
  }
  auto spu = std::make_unique<TilesortSpu>(std::move(layout), std::move(links), std::move(infos),
                                           std::move(o));
  spu->set_server_count(servers.size());
  spu->set_host(&args.host);
  return spu;
}

const SpuDescriptor kDescriptor{kSpuAbi,
                                kDispatchAbi,
                                "tilesort",
                                "splits the stream across a tiled wall's servers (sort-first)",
                                true,
                                kOptions,
                                std::size(kOptions),
                                &create};

}  // namespace
}  // namespace tessera::tilesort

TESSERA_SPU_EXPORT(tessera::tilesort::kDescriptor)
