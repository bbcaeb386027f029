#pragma once

#include <time.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "perf_core.h"
#include "tessera/spu/spu.h"

namespace tessera::perf {

inline std::uint64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

// Adds the time until it goes out of scope, after the forwarded call has returned its value.
struct Stopwatch {
  explicit Stopwatch(std::uint64_t& sum) : sum_(sum), start_(monotonic_ns()) {}
  ~Stopwatch() { sum_ += monotonic_ns() - start_; }
  std::uint64_t& sum_;
  std::uint64_t start_;
};

// Where rows go: a file opened for appending, so that several instances (crserver's
// clients, or processes given one name) can share it; every dump is one write(2).
class Output {
 public:
  // `csv`: the header is written first when the file is empty. "stderr" writes to fd 2.
  static std::unique_ptr<Output> open(const std::string& path, bool csv, std::string* error);
  ~Output();
  void write(const std::string& text);

 private:
  Output(int fd, bool owns) : fd_(fd), owns_(owns) {}
  int fd_;
  bool owns_;
};

struct Settings {
  bool csv = false;
  long every = 1;
  bool on_finish = false;
  bool on_flush = false;
  bool server_side = false;
};

class PerfSpu : public Spu {
 public:
  PerfSpu(const SpuArgs& args, Settings settings, Labels labels, std::unique_ptr<Output> out);
  ~PerfSpu() override;
  void shutdown() override;

  // The instance pointer of a slot counted by the generic thunk: which command it is and
  // where the call goes next.
  struct Entry {
    PerfSpu* owner;
    RawSlot next;
    std::uint32_t slot;
    std::uint8_t timer;  // Timer, or kNoTimer
    VertexRole role;
  };

  // Called by the slot functions.
  void call(std::size_t slot) { ++frame_.calls[slot]; }
  void provoke() {
    if (in_begin_) ++begin_vertices_;
  }
  std::uint64_t& timer(Timer t) { return frame_.time_ns[t]; }
  void begin(GLenum mode);
  void end();
  void draw(DrawKind kind, GLenum mode, std::uint64_t vertices, std::uint64_t instances);
  void texture(TextureOp op, int dims, GLenum format, GLenum type, GLsizei w, GLsizei h, GLsizei d,
               const void* pixels);
  void texture_bytes(TextureOp op, int dims, std::uint64_t bytes) {
    frame_.texture_bytes[op][dims - 1] += bytes;
  }
  void compressed(TextureOp op, int dims, GLsizei size, const void* data);
  // Bytes of a w x h x d image of format/type tightly packed (0 for what GL would refuse).
  std::uint64_t tight(GLenum format, GLenum type, GLsizei w, GLsizei h, GLsizei d) const;
  // The same for an image the program passes: 0 when `pixels` is NULL without a pixel
  // unpack buffer (GL only allocates).
  std::uint64_t image_bytes(GLenum format, GLenum type, GLsizei w, GLsizei h, GLsizei d,
                            const void* pixels) const;
  void new_list(GLuint list, GLenum mode);
  void end_list() { compiling_ = 0; }
  void call_list(GLuint list);
  void call_lists(GLsizei n, GLenum type, const void* lists);
  void list_base(GLuint base) { list_base_ = base; }
  void delete_lists(GLuint list, GLsizei range);
  void bind_buffer(GLenum target, GLuint buffer);
  void buffer_data(GLsizeiptr size, const void* data);
  void buffer_subdata(GLsizeiptr size, const void* data);
  void pixels_draw(std::uint64_t bytes) { frame_.pixels_draw += bytes; }
  void pixels_read(std::uint64_t bytes) { frame_.pixels_read += bytes; }
  void swapped();
  void finished();
  void flushed();
  void parameter(GLenum target, GLint value);
  void parameter_v(GLenum target, GLenum type, GLsizei count, const void* values);

  const DispatchTable& next() const { return next_; }

 private:
  struct ListRecord {
    DrawCounts draws;
  };
  void install_counting();
  void install_hooks();
  std::vector<ConnectionCounters> connections() const;
  void dump(const char* trigger);
  void write_row(const char* trigger, const Counters& c, const std::vector<ConnectionCounters>& net,
                 std::uint64_t interval_ns);

  DispatchTable next_;
  Settings settings_;
  Labels labels_;
  std::unique_ptr<Output> out_;
  SpuHost& host_;
  std::vector<const Spu*> downstream_;
  std::unique_ptr<Entry[]> entries_;
  std::vector<Category> categories_;

  Counters frame_, total_;
  std::vector<ConnectionCounters> net_start_, net_last_;
  std::chrono::steady_clock::time_point start_, last_dump_;
  std::uint64_t frame_index_ = 0;
  long swaps_since_dump_ = 0;
  bool done_ = false;

  bool in_begin_ = false;
  GLenum begin_mode_ = 0;
  std::uint64_t begin_vertices_ = 0;
  GLuint compiling_ = 0;
  bool compile_only_ = false;
  GLuint list_base_ = 0;
  std::unordered_map<GLuint, ListRecord> lists_;
  bool unpack_buffer_ = false;  // a GL_PIXEL_UNPACK_BUFFER is bound: pixel pointers are offsets
};

}  // namespace tessera::perf
