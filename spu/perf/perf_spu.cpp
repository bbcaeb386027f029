// perf: counts what goes through it and passes every call on unchanged. Rows of counters go
// to a file at every Nth swap, at glFinish/glFlush if asked, when the program asks
// (glChromiumParameteriCR(GL_PERF_DUMP_COUNTERS_CR, 0)) and, with totals, at exit. The
// schema is docs/perf.md.

#include "perf_spu.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "tessera/log.h"
#include "tessera/packer/codec.h"
#include "tessera/packer/pixels.h"

namespace tessera::perf {
namespace {

// sdk/include/GL/tessera_cr.h (Chromium's values); no GL header is included here.
constexpr GLenum kPERF_DUMP_COUNTERS = 0x8AFF, kPERF_SET_TOKEN = 0x8B00,
                 kPERF_SET_DUMP_ON_SWAP = 0x8B01, kPERF_SET_DUMP_ON_FINISH = 0x8B02,
                 kPERF_SET_DUMP_ON_FLUSH = 0x8B03;
constexpr GLenum kCOMPILE = 0x1300;
constexpr GLenum kBYTE = 0x1400, kUNSIGNED_BYTE = 0x1401, kSHORT = 0x1402, kUNSIGNED_SHORT = 0x1403,
                 kINT = 0x1404, kUNSIGNED_INT = 0x1405, kFLOAT = 0x1406, k2_BYTES = 0x1407,
                 k3_BYTES = 0x1408, k4_BYTES = 0x1409;

double wall_seconds() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count() / 1e6;
}

std::uint64_t count_of(GLsizei n) {
  return n > 0 ? static_cast<std::uint64_t>(n) : 0;
}

}  // namespace

// --- Output ----------------------------------------------------------------------------------

std::unique_ptr<Output> Output::open(const std::string& path, bool csv, std::string* error) {
  if (path == "stderr") {
    std::unique_ptr<Output> o(new Output(2, false));
    if (csv) o->write(csv_header());
    return o;
  }
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = "cannot open file '" + path + "': " + std::strerror(errno);
    return nullptr;
  }
  std::unique_ptr<Output> o(new Output(fd, true));
  if (csv) {
    // Under the lock, so that of several writers sharing the file exactly one writes it.
    flock(fd, LOCK_EX);
    struct stat st {};
    if (fstat(fd, &st) == 0 && st.st_size == 0) o->write(csv_header());
    flock(fd, LOCK_UN);
  }
  return o;
}

Output::~Output() {
  if (owns_) ::close(fd_);
}

void Output::write(const std::string& text) {
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    ssize_t n = ::write(fd_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      log_error(std::string("perf: cannot write a row: ") + std::strerror(errno));
      return;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

// --- Counting --------------------------------------------------------------------------------

PerfSpu::PerfSpu(const SpuArgs& args, Settings settings, Labels labels, std::unique_ptr<Output> out)
    : next_(args.next),
      settings_(settings),
      labels_(std::move(labels)),
      out_(std::move(out)),
      host_(args.host),
      downstream_(args.downstream.begin(), args.downstream.end()) {
  table = args.next;
  install_counting();
  install_hooks();
  // What the connections carried before (the handshake) is nobody's frame.
  net_start_ = net_last_ = connections();
  start_ = last_dump_ = std::chrono::steady_clock::now();
}

PerfSpu::~PerfSpu() {
  shutdown();
}

std::vector<ConnectionCounters> PerfSpu::connections() const {
  std::vector<ConnectionCounters> c;
  ConnectionCounters client;
  if (host_.client_connection(&client)) c.push_back(client);
  for (const Spu* s : downstream_) s->connections(&c);
  return c;
}

void PerfSpu::begin(GLenum mode) {
  in_begin_ = true;
  begin_mode_ = mode;
  begin_vertices_ = 0;
}

void PerfSpu::end() {
  if (!in_begin_) return;  // GL's error; nothing was drawn
  in_begin_ = false;
  draw(kImmediate, begin_mode_, begin_vertices_, 1);
}

void PerfSpu::draw(DrawKind kind, GLenum mode, std::uint64_t vertices, std::uint64_t instances) {
  int m = mode_index(mode);
  std::uint64_t v = vertices * instances, p = primitives(mode, vertices) * instances;
  if (compiling_) {
    ListRecord& r = lists_[compiling_];
    r.draws.vertices[kList][m] += v;
    r.draws.primitives[kList][m] += p;
    if (compile_only_) kind = kCompiled;
  }
  frame_.draws.vertices[kind][m] += v;
  frame_.draws.primitives[kind][m] += p;
}

std::uint64_t PerfSpu::tight(GLenum format, GLenum type, GLsizei w, GLsizei h, GLsizei d) const {
  if (w <= 0 || h <= 0 || d <= 0) return 0;
  std::optional<std::uint64_t> b = pixels::tight_bytes(format, type, w, h, d);
  return b && *b < codec::kTooBig ? *b : 0;
}

std::uint64_t PerfSpu::image_bytes(GLenum format, GLenum type, GLsizei w, GLsizei h, GLsizei d,
                                   const void* pixels) const {
  // NULL only allocates, unless a pixel unpack buffer is bound (then it is offset 0).
  if (!pixels && !unpack_buffer_) return 0;
  return tight(format, type, w, h, d);
}

void PerfSpu::compressed(TextureOp op, int dims, GLsizei size, const void* data) {
  if (size > 0 && (data || unpack_buffer_))
    texture_bytes(op, dims, static_cast<std::uint64_t>(size));
}

void PerfSpu::texture(TextureOp op, int dims, GLenum format, GLenum type, GLsizei w, GLsizei h,
                      GLsizei d, const void* pixels) {
  texture_bytes(op, dims, image_bytes(format, type, w, h, d, pixels));
}

void PerfSpu::new_list(GLuint list, GLenum mode) {
  if (list == 0 || compiling_) return;  // GL_INVALID_VALUE / GL_INVALID_OPERATION
  ++frame_.lists_defined;
  lists_[list] = ListRecord{};
  compiling_ = list;
  compile_only_ = mode == kCOMPILE;
}

void PerfSpu::call_list(GLuint list) {
  auto it = lists_.find(list);
  if (compiling_ && compiling_ != list && it != lists_.end()) {
    // What the nested list draws now becomes part of the one being compiled.
    lists_[compiling_].draws.add(it->second.draws);
    it = lists_.find(list);
  }
  if (compiling_ && compile_only_) return;
  ++frame_.lists_called;
  if (it != lists_.end()) frame_.draws.add(it->second.draws);
}

void PerfSpu::call_lists(GLsizei n, GLenum type, const void* lists) {
  if (n <= 0 || !lists) return;
  auto* b = static_cast<const unsigned char*>(lists);
  for (GLsizei i = 0; i < n; ++i) {
    long long id = 0;
    switch (type) {
      case kBYTE:
        id = static_cast<const GLbyte*>(lists)[i];
        break;
      case kUNSIGNED_BYTE:
        id = b[i];
        break;
      case kSHORT:
        id = static_cast<const GLshort*>(lists)[i];
        break;
      case kUNSIGNED_SHORT:
        id = static_cast<const GLushort*>(lists)[i];
        break;
      case kINT:
        id = static_cast<const GLint*>(lists)[i];
        break;
      case kUNSIGNED_INT:
        id = static_cast<const GLuint*>(lists)[i];
        break;
      case kFLOAT:
        id = static_cast<long long>(static_cast<const GLfloat*>(lists)[i]);
        break;
      case k2_BYTES:
        id = b[2 * i] * 256 + b[2 * i + 1];
        break;
      case k3_BYTES:
        id = (b[3 * i] * 256 + b[3 * i + 1]) * 256 + b[3 * i + 2];
        break;
      case k4_BYTES:
        id = ((static_cast<long long>(b[4 * i]) * 256 + b[4 * i + 1]) * 256 + b[4 * i + 2]) * 256 +
             b[4 * i + 3];
        break;
      default:
        return;  // GL_INVALID_ENUM: nothing is called
    }
    call_list(static_cast<GLuint>(list_base_ + id));
  }
}

void PerfSpu::delete_lists(GLuint list, GLsizei range) {
  for (GLsizei i = 0; i < range; ++i) lists_.erase(list + static_cast<GLuint>(i));
}

void PerfSpu::bind_buffer(GLenum target, GLuint buffer) {
  if (target == pixels::kPixelUnpackBuffer) unpack_buffer_ = buffer != 0;
}

void PerfSpu::buffer_data(GLsizeiptr size, const void* data) {
  if (size <= 0) return;
  frame_.buffer_allocated += static_cast<std::uint64_t>(size);
  if (data) frame_.buffer_data += static_cast<std::uint64_t>(size);
}

void PerfSpu::buffer_subdata(GLsizeiptr size, const void* data) {
  if (size > 0 && data) frame_.buffer_subdata += static_cast<std::uint64_t>(size);
}

// --- Triggers --------------------------------------------------------------------------------

void PerfSpu::swapped() {
  ++frame_.frames;
  ++swaps_since_dump_;
  if (settings_.every > 0 && swaps_since_dump_ >= settings_.every) {
    swaps_since_dump_ = 0;
    dump("swap");
  }
  ++frame_index_;
}

void PerfSpu::finished() {
  if (settings_.on_finish) dump("finish");
}

void PerfSpu::flushed() {
  if (settings_.on_flush) dump("flush");
}

void PerfSpu::parameter(GLenum target, GLint value) {
  switch (target) {
    case kPERF_DUMP_COUNTERS:
      dump("request");
      break;
    case kPERF_SET_DUMP_ON_SWAP:
      if (value < 0) {
        log_warn("perf: GL_PERF_SET_DUMP_ON_SWAP_CR " + std::to_string(value) +
                 " is not a swap count; keeping " + std::to_string(settings_.every));
        break;
      }
      settings_.every = value;
      swaps_since_dump_ = 0;
      break;
    case kPERF_SET_DUMP_ON_FINISH:
      settings_.on_finish = value != 0;
      break;
    case kPERF_SET_DUMP_ON_FLUSH:
      settings_.on_flush = value != 0;
      break;
  }
}

void PerfSpu::parameter_v(GLenum target, GLenum type, GLsizei count, const void* values) {
  if (target != kPERF_SET_TOKEN) return;
  if ((type != kUNSIGNED_BYTE && type != kBYTE) || count < 0 || (count > 0 && !values)) {
    log_warn(
        "perf: GL_PERF_SET_TOKEN_CR wants text as GL_UNSIGNED_BYTE with a count; the "
        "token stays '" +
        labels_.token + "'");
    return;
  }
  const char* text = static_cast<const char*>(values);
  labels_.token.assign(text, strnlen(text, static_cast<std::size_t>(count)));
}

void PerfSpu::write_row(const char* trigger, const Counters& c,
                        const std::vector<ConnectionCounters>& net, std::uint64_t interval_ns) {
  Row row;
  row.labels = &labels_;
  for (const ConnectionCounters& n : net) row.peers.push_back(n.peer);
  row.time = wall_seconds();
  row.frame = frame_index_;
  row.trigger = trigger;
  row.frames = c.frames;
  row.interval_ns = interval_ns;
  flatten(c, categories_, net, settings_.server_side, &row.counters);
  out_->write(settings_.csv ? format_csv(row) : format_json(row));
}

void PerfSpu::dump(const char* trigger) {
  if (!out_ || done_) return;
  auto now = std::chrono::steady_clock::now();
  std::vector<ConnectionCounters> net = connections();
  std::uint64_t ns = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(now - last_dump_).count());
  write_row(trigger, frame_, difference(net, net_last_), ns);
  net_last_ = std::move(net);
  last_dump_ = now;
  total_.add(frame_);
  frame_.clear();
}

void PerfSpu::shutdown() {
  if (done_) return;
  if (out_) {
    total_.add(frame_);
    frame_.clear();
    auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::steady_clock::now() - start_);
    write_row("exit", total_, difference(connections(), net_start_),
              static_cast<std::uint64_t>(ns.count()));
  }
  done_ = true;
  out_.reset();
}

// --- Slot functions with arguments -----------------------------------------------------------

// `before(p, args...)` runs first, then the call goes on; the slot is counted as usual.
#define PERF_HOOK(name, before)                       \
  table.name = {[](void* s, auto... a) {              \
                  auto* p = static_cast<PerfSpu*>(s); \
                  p->call(slot::name);                \
                  (before)(p, a...);                  \
                  return p->next().name(a...);        \
                },                                    \
                this}

// The same, timed under `timer`.
#define PERF_HOOK_TIMED(name, timer_id, before)       \
  table.name = {[](void* s, auto... a) {              \
                  auto* p = static_cast<PerfSpu*>(s); \
                  p->call(slot::name);                \
                  (before)(p, a...);                  \
                  Stopwatch w(p->timer(timer_id));    \
                  return p->next().name(a...);        \
                },                                    \
                this}

// A void command, timed, with `after(p)` once it has returned (the triggers).
#define PERF_AFTER(name, timer_id, after)             \
  table.name = {[](void* s, auto... a) {              \
                  auto* p = static_cast<PerfSpu*>(s); \
                  p->call(slot::name);                \
                  {                                   \
                    Stopwatch w(p->timer(timer_id));  \
                    p->next().name(a...);             \
                  }                                   \
                  (after)(p, a...);                   \
                },                                    \
                this}

// A void command with `after(p, args...)` once it has returned, untimed.
#define PERF_THEN(name, after)                        \
  table.name = {[](void* s, auto... a) {              \
                  auto* p = static_cast<PerfSpu*>(s); \
                  p->call(slot::name);                \
                  p->next().name(a...);               \
                  (after)(p, a...);                   \
                },                                    \
                this}

void PerfSpu::install_hooks() {
  using P = PerfSpu*;
  // Immediate mode: glVertex* are counted by the generic slot functions (VertexRole).
  PERF_HOOK(glBegin, [](P p, GLenum mode) { p->begin(mode); });
  table.glEnd = {[](void* s) {
                   auto* p = static_cast<PerfSpu*>(s);
                   p->call(slot::glEnd);
                   p->next().glEnd();
                   p->end();
                 },
                 this};

  // Arrays.
  static constexpr auto arrays = [](P p, GLenum mode, GLint, GLsizei n) {
    p->draw(kArrays, mode, count_of(n), 1);
  };
  PERF_HOOK(glDrawArrays, arrays);
  PERF_HOOK(glDrawArraysEXT, arrays);
  static constexpr auto multi_arrays = [](P p, GLenum mode, const GLint*, const GLsizei* n,
                                          GLsizei draws) {
    for (GLsizei i = 0; n && i < draws; ++i) p->draw(kArrays, mode, count_of(n[i]), 1);
  };
  PERF_HOOK(glMultiDrawArrays, multi_arrays);
  PERF_HOOK(glMultiDrawArraysEXT, multi_arrays);

  // Indexed.
  static constexpr auto elements = [](P p, GLenum mode, GLsizei n, auto...) {
    p->draw(kIndexed, mode, count_of(n), 1);
  };
  PERF_HOOK(glDrawElements, elements);
  PERF_HOOK(glDrawElementsBaseVertex, elements);
  static constexpr auto range = [](P p, GLenum mode, GLuint, GLuint, GLsizei n, auto...) {
    p->draw(kIndexed, mode, count_of(n), 1);
  };
  PERF_HOOK(glDrawRangeElements, range);
  PERF_HOOK(glDrawRangeElementsEXT, range);
  PERF_HOOK(glDrawRangeElementsBaseVertex, range);
  static constexpr auto multi_elements = [](P p, GLenum mode, const GLsizei* n, GLenum,
                                            const void* const*, GLsizei draws, auto...) {
    for (GLsizei i = 0; n && i < draws; ++i) p->draw(kIndexed, mode, count_of(n[i]), 1);
  };
  PERF_HOOK(glMultiDrawElements, multi_elements);
  PERF_HOOK(glMultiDrawElementsEXT, multi_elements);
  PERF_HOOK(glMultiDrawElementsBaseVertex, multi_elements);

  // Instanced.
  static constexpr auto arrays_instanced = [](P p, GLenum mode, GLint, GLsizei n, GLsizei inst,
                                              auto...) {
    p->draw(kInstanced, mode, count_of(n), count_of(inst));
  };
  PERF_HOOK(glDrawArraysInstanced, arrays_instanced);
  PERF_HOOK(glDrawArraysInstancedARB, arrays_instanced);
  PERF_HOOK(glDrawArraysInstancedEXT, arrays_instanced);
  PERF_HOOK(glDrawArraysInstancedBaseInstance, arrays_instanced);
  static constexpr auto elements_instanced = [](P p, GLenum mode, GLsizei n, GLenum, const void*,
                                                GLsizei inst, auto...) {
    p->draw(kInstanced, mode, count_of(n), count_of(inst));
  };
  PERF_HOOK(glDrawElementsInstanced, elements_instanced);
  PERF_HOOK(glDrawElementsInstancedARB, elements_instanced);
  PERF_HOOK(glDrawElementsInstancedEXT, elements_instanced);
  PERF_HOOK(glDrawElementsInstancedBaseVertex, elements_instanced);
  PERF_HOOK(glDrawElementsInstancedBaseInstance, elements_instanced);
  PERF_HOOK(glDrawElementsInstancedBaseVertexBaseInstance, elements_instanced);

  // Textures: the image's bytes tightly packed, as they travel (docs/perf.md).
  PERF_HOOK(glTexImage1D, [](P p, GLenum, GLint, GLint, GLsizei w, GLint, GLenum f, GLenum t,
                             const void* px) { p->texture(kImage, 1, f, t, w, 1, 1, px); });
  PERF_HOOK(glTexImage2D,
            [](P p, GLenum, GLint, GLint, GLsizei w, GLsizei h, GLint, GLenum f, GLenum t,
               const void* px) { p->texture(kImage, 2, f, t, w, h, 1, px); });
  static constexpr auto image3d = [](P p, GLenum, GLint, auto, GLsizei w, GLsizei h, GLsizei d,
                                     GLint, GLenum f, GLenum t,
                                     const void* px) { p->texture(kImage, 3, f, t, w, h, d, px); };
  PERF_HOOK(glTexImage3D, image3d);
  PERF_HOOK(glTexImage3DEXT, image3d);
  static constexpr auto sub1d = [](P p, auto, GLint, GLint, GLsizei w, GLenum f, GLenum t,
                                   const void* px) { p->texture(kSubImage, 1, f, t, w, 1, 1, px); };
  PERF_HOOK(glTexSubImage1D, sub1d);
  PERF_HOOK(glTexSubImage1DEXT, sub1d);
  PERF_HOOK(glTextureSubImage1D, sub1d);
  static constexpr auto sub2d = [](P p, auto, GLint, GLint, GLint, GLsizei w, GLsizei h, GLenum f,
                                   GLenum t,
                                   const void* px) { p->texture(kSubImage, 2, f, t, w, h, 1, px); };
  PERF_HOOK(glTexSubImage2D, sub2d);
  PERF_HOOK(glTexSubImage2DEXT, sub2d);
  PERF_HOOK(glTextureSubImage2D, sub2d);
  static constexpr auto sub3d = [](P p, auto, GLint, GLint, GLint, GLint, GLsizei w, GLsizei h,
                                   GLsizei d, GLenum f, GLenum t,
                                   const void* px) { p->texture(kSubImage, 3, f, t, w, h, d, px); };
  PERF_HOOK(glTexSubImage3D, sub3d);
  PERF_HOOK(glTexSubImage3DEXT, sub3d);
  PERF_HOOK(glTextureSubImage3D, sub3d);
  // Compressed images say their size.
  PERF_HOOK(glCompressedTexImage1D, [](P p, GLenum, GLint, GLenum, GLsizei, GLint, GLsizei n,
                                       const void* d) { p->compressed(kImage, 1, n, d); });
  PERF_HOOK(glCompressedTexImage2D,
            [](P p, GLenum, GLint, GLenum, GLsizei, GLsizei, GLint, GLsizei n, const void* d) {
              p->compressed(kImage, 2, n, d);
            });
  PERF_HOOK(glCompressedTexImage3D,
            [](P p, GLenum, GLint, GLenum, GLsizei, GLsizei, GLsizei, GLint, GLsizei n,
               const void* d) { p->compressed(kImage, 3, n, d); });
  PERF_HOOK(glCompressedTexSubImage1D, [](P p, GLenum, GLint, GLint, GLsizei, GLenum, GLsizei n,
                                          const void* d) { p->compressed(kSubImage, 1, n, d); });
  PERF_HOOK(glCompressedTexSubImage2D,
            [](P p, GLenum, GLint, GLint, GLint, GLsizei, GLsizei, GLenum, GLsizei n,
               const void* d) { p->compressed(kSubImage, 2, n, d); });
  PERF_HOOK(glCompressedTexSubImage3D,
            [](P p, GLenum, GLint, GLint, GLint, GLint, GLsizei, GLsizei, GLsizei, GLenum,
               GLsizei n, const void* d) { p->compressed(kSubImage, 3, n, d); });
  PERF_HOOK(glDrawPixels, [](P p, GLsizei w, GLsizei h, GLenum f, GLenum t, const void* px) {
    p->pixels_draw(p->image_bytes(f, t, w, h, 1, px));
  });
  PERF_HOOK_TIMED(glReadPixels, kTimeSync,
                  [](P p, GLint, GLint, GLsizei w, GLsizei h, GLenum f, GLenum t, void*) {
                    // Always counted: with a pack buffer bound NULL is offset 0.
                    p->pixels_read(p->tight(f, t, w, h, 1));
                  });

  // Display lists.
  PERF_HOOK(glNewList, [](P p, GLuint list, GLenum mode) { p->new_list(list, mode); });
  PERF_HOOK(glEndList, [](P p) { p->end_list(); });
  PERF_HOOK(glCallList, [](P p, GLuint list) { p->call_list(list); });
  PERF_HOOK(glCallLists,
            [](P p, GLsizei n, GLenum type, const void* l) { p->call_lists(n, type, l); });
  PERF_HOOK(glListBase, [](P p, GLuint base) { p->list_base(base); });
  PERF_HOOK(glDeleteLists, [](P p, GLuint list, GLsizei range) { p->delete_lists(list, range); });

  // Buffer objects.
  static constexpr auto bind = [](P p, GLenum target, GLuint buffer) {
    p->bind_buffer(target, buffer);
  };
  PERF_HOOK(glBindBuffer, bind);
  PERF_HOOK(glBindBufferARB, bind);
  static constexpr auto data = [](P p, auto, auto size, const void* d, auto) {
    p->buffer_data(size, d);
  };
  PERF_HOOK(glBufferData, data);
  PERF_HOOK(glBufferDataARB, data);
  PERF_HOOK(glNamedBufferData, data);
  PERF_HOOK(glBufferStorage, data);
  PERF_HOOK(glNamedBufferStorage, data);
  static constexpr auto subdata = [](P p, auto, auto, auto size, const void* d) {
    p->buffer_subdata(size, d);
  };
  PERF_HOOK(glBufferSubData, subdata);
  PERF_HOOK(glBufferSubDataARB, subdata);
  PERF_HOOK(glNamedBufferSubData, subdata);

  // Triggers.
  PERF_AFTER(glXSwapBuffers, kTimeSwap, [](P p, auto...) { p->swapped(); });
  PERF_AFTER(crSwapBuffers, kTimeSwap, [](P p, auto...) { p->swapped(); });
  PERF_AFTER(glFinish, kTimeFinish, [](P p) { p->finished(); });
  PERF_AFTER(glFlush, kTimeFlush, [](P p) { p->flushed(); });
  // Passed on first, always: perf SPUs further down (the server's) see the same request.
  PERF_THEN(glChromiumParameteriCR,
            [](P p, GLenum target, GLint value) { p->parameter(target, value); });
  PERF_THEN(glChromiumParametervCR, [](P p, GLenum target, GLenum type, GLsizei n, const void* v) {
    p->parameter_v(target, type, n, v);
  });
}

// --- Options and creation --------------------------------------------------------------------

namespace {

const char* const kDefaultFile = "perf-{host}-{pid}.jsonl";

const OptionSpec kOptions[] = {
    {"file", OptionType::kString, kDefaultFile,
     "output path ({pid} {host} {rank} {instance} are replaced), or stderr"},
    {"format", OptionType::kEnum, "jsonl", "one JSON object per row, or CSV (long format)",
     "jsonl|csv"},
    {"every", OptionType::kInt, "1", "dump every N swaps (0: only on request and at exit)"},
    {"on_finish", OptionType::kBool, "false", "dump at every glFinish"},
    {"on_flush", OptionType::kBool, "false", "dump at every glFlush"},
    {"token", OptionType::kString, "", "a label of yours in every row"},
    {"server", OptionType::kString, "",
     "which side this is in the rows (default: app in the faker, the server's name on crserver)"},
};

std::string replace_all(std::string s, const std::string& what, const std::string& with) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + with.size()))
    s.replace(at, what.size(), with);
  return s;
}

std::unique_ptr<Spu> create(const SpuArgs& args, std::string* error) {
  const OptionValues& o = args.options;
  Settings s;
  s.csv = o.get_string("format") == "csv";
  s.every = static_cast<long>(o.get_int("every"));
  if (s.every < 0) {
    *error = "option every=" + std::to_string(s.every) + " is not a swap count (0 or more)";
    return nullptr;
  }
  s.on_finish = o.get_bool("on_finish");
  s.on_flush = o.get_bool("on_flush");
  ConnectionCounters client;
  s.server_side = args.host.client_connection(&client);

  Labels l;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  l.host = host;
  l.pid = static_cast<long>(getpid());
  if (const char* r = std::getenv("CR_RANK"); r && *r) {
    char* end = nullptr;
    l.rank = std::strtol(r, &end, 10);
    if (*end || l.rank < 0) {
      *error = std::string("CR_RANK='") + r + "' is not a rank (a number, 0 or more)";
      return nullptr;
    }
  }
  l.side = s.server_side ? "server" : "app";
  l.server = o.get_string("server");
  if (l.server.empty()) {
    const char* name = std::getenv("CR_SERVER_NAME");
    l.server = !s.server_side ? "app" : name && *name ? name : args.host.process_name();
  }
  l.token = o.get_string("token");
  l.instance = args.host.chain_number();
  l.position = args.position;

  std::unique_ptr<Output> out;
  if (!args.host.probe()) {
    std::string file = o.get_string("file");
    if (file == kDefaultFile && s.csv) file = "perf-{host}-{pid}.csv";
    file = replace_all(file, "{pid}", std::to_string(l.pid));
    file = replace_all(file, "{host}", l.host);
    file = replace_all(file, "{rank}", std::to_string(l.rank));
    file = replace_all(file, "{instance}", std::to_string(l.instance));
    out = Output::open(file, s.csv, error);
    if (!out) return nullptr;
  }
  return std::make_unique<PerfSpu>(args, s, std::move(l), std::move(out));
}

const SpuDescriptor kDescriptor{kSpuAbi,
                                kDispatchAbi,
                                "perf",
                                "counts calls, vertices, bytes and time per frame, then passes "
                                "every call on",
                                false,
                                kOptions,
                                std::size(kOptions),
                                &create};

}  // namespace
}  // namespace tessera::perf

TESSERA_SPU_EXPORT(tessera::perf::kDescriptor)
