// The stream's throughput: a program's calls through the faker and the pack SPU over loopback
// TCP into a real crserver process whose chain is the null SPU, against raw loopback TCP
// measured in the same run (the same bytes in the same writes through a plain socket with the
// same socket settings, read and dropped by a thread), so machine speed cancels out of the
// ratio.
//   (a) immediate mode: glVertex3f calls per second; the baseline is the calls per second
//       raw TCP could carry at 24 wire bytes a call. Target: 100 M calls/s.
//   (b) texture uploads: 64 MiB as four 2048x2048 RGBA8 images (two glTexImage2D, two
//       glTexSubImage2D, each from its own memory), MB/s. Target: 0.80 of raw.
//   (c) buffer uploads: 64 MiB of glBufferData in 4 MiB pieces, MB/s (no target; the same
//       bulk path as (b) without the pixel code).
// Every figure is timed until a glFinish round trip returns, so the server has decoded all of
// it. Each is the median of --reps runs after one warm-up run (which also lets the server
// grow its receive buffers, as it would for any program that uploads more than once).
// Numbers are printed, never asserted: these machines are noisy.

#include <GL/glx.h>
#include <arpa/inet.h>
#include <dirent.h>
#include <dlfcn.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#ifndef TESSERA_FAKER_PATH
#error "TESSERA_FAKER_PATH must name libcrfaker.so"
#endif
#ifndef TESSERA_CRSERVER_PATH
#error "TESSERA_CRSERVER_PATH must name crserver"
#endif

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kTargetCallsPerSecond = 100e6;
constexpr double kTargetBulkRatio = 0.80;
// glVertex3f on the wire: 8 header + 12 operands, padded to 8.
constexpr double kVertexBytes = 24;
// What the pack SPU's packer sends at once (its buffer), and so the raw side's write size.
constexpr std::size_t kCommandBuffer = 1 << 20;
constexpr int kTexSide = 2048;
constexpr std::size_t kTexBytes = std::size_t{kTexSide} * kTexSide * 4;
constexpr int kTextures = 4;
constexpr std::size_t kBufferPiece = 4u << 20, kBulkTotal = 64u << 20;

struct Options {
  long calls = 20'000'000;
  int reps = 5;
  bool encode_only = false;
  std::string server;  // a running server instead of our own (for profiling it)
  std::string only;    // one figure: immediate, textures or buffers
};

[[noreturn]] void usage(const char* argv0, int status) {
  std::fprintf(status ? stderr : stdout,
               "usage: %s [--calls N] [--reps R] [--encode-only | --server ADDR] [--only FIGURE]\n"
               "  --calls N      glVertex3f calls per immediate-mode run (default 20000000)\n"
               "  --reps R       timed runs of each figure, after one warm-up (default 5)\n"
               "  --encode-only  the client side alone: the stream goes to null:, no server\n"
               "  --server ADDR  use a running crserver (its chain should be null) instead of\n"
               "                 starting one; no server CPU time is reported then\n"
               "  --only FIGURE  immediate, textures or buffers: that one alone\n",
               argv0);
  std::exit(status);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage(argv[0], 2);
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--calls")) {
      o.calls = std::atol(value());
    } else if (!std::strcmp(argv[i], "--reps")) {
      o.reps = std::atoi(value());
    } else if (!std::strcmp(argv[i], "--encode-only")) {
      o.encode_only = true;
    } else if (!std::strcmp(argv[i], "--server")) {
      o.server = value();
    } else if (!std::strcmp(argv[i], "--only")) {
      o.only = value();
      if (o.only != "immediate" && o.only != "textures" && o.only != "buffers") usage(argv[0], 2);
    } else if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      usage(argv[0], 0);
    } else {
      usage(argv[0], 2);
    }
  }
  if (o.calls <= 0 || o.reps <= 0 || (o.encode_only && !o.server.empty())) usage(argv[0], 2);
  return o;
}

[[noreturn]] void die(const std::string& m) {
  std::fprintf(stderr, "bench_stream: %s\n", m.c_str());
  std::exit(1);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

// Wall-clock seconds of `f`: the work is spread over two processes and the kernel.
double timed(const std::function<void()>& f) {
  auto t0 = Clock::now();
  f();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// CPU time of this process (every thread, user and kernel), in seconds. On a loaded machine
// it says what the work costs, where wall-clock time also says how long it waited for a core.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// The same for another process: the sum of its threads' run time (schedstat, nanoseconds).
double other_cpu_seconds(pid_t pid) {
  if (pid <= 0) return 0;
  std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  DIR* d = opendir(tasks.c_str());
  if (!d) return 0;
  double sum = 0;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream f(tasks + "/" + e->d_name + "/schedstat");
    double ns = 0;
    if (f >> ns) sum += ns * 1e-9;
  }
  closedir(d);
  return sum;
}

// The crserver, on a free loopback port, and its scratch folder; both go at exit.
struct Server {
  pid_t pid = 0;
  std::string dir;
};
Server g_server;

void stop_server() {
  if (g_server.pid > 0) {
    kill(g_server.pid, SIGTERM);
    waitpid(g_server.pid, nullptr, 0);
    g_server.pid = 0;
  }
  if (!g_server.dir.empty()) {
    unlink((g_server.dir + "/port").c_str());
    rmdir(g_server.dir.c_str());
    g_server.dir.clear();
  }
}

std::string start_server() {
  char tmpl[] = "/tmp/bench_stream.XXXXXX";
  if (!mkdtemp(tmpl)) die("mkdtemp failed");
  g_server.dir = tmpl;
  std::atexit(stop_server);
  std::string port_file = g_server.dir + "/port";
  pid_t parent = getpid();
  g_server.pid = fork();
  if (g_server.pid < 0) die("fork failed");
  if (g_server.pid == 0) {
    // Goes with the benchmark even when it is killed.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);
    execl(TESSERA_CRSERVER_PATH, "crserver", "--listen", "tcp://127.0.0.1:0", "--chain", "null",
          "--port-file", port_file.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 500; ++i) {
    std::ifstream f(port_file);
    std::string addr;
    if (f >> addr) return addr;
    int status = 0;
    if (waitpid(g_server.pid, &status, WNOHANG) == g_server.pid) {
      g_server.pid = 0;
      die("crserver exited before it listened");
    }
    usleep(20000);
  }
  die("crserver did not write its port within 10 s");
}

// Raw loopback TCP: one connection for the whole run, as the stream has, with TCP_NODELAY on
// both ends as the stream's sockets have and the kernel's default buffer sizing. A run writes
// `bytes` in `chunk`-sized writes from one buffer; a thread reads them into a buffer of the
// same size and drops them (the server, too, receives a message into one buffer). Timed until
// the reader has the last byte.
class RawTcp {
 public:
  RawTcp() {
    int ls = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (ls < 0 || bind(ls, reinterpret_cast<sockaddr*>(&a), sizeof a) || listen(ls, 1) ||
        getsockname(ls, reinterpret_cast<sockaddr*>(&a), &len))
      die("raw tcp: cannot listen on loopback");
    out_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (out_ < 0 || connect(out_, reinterpret_cast<sockaddr*>(&a), sizeof a))
      die("raw tcp: cannot connect");
    in_ = accept(ls, nullptr, nullptr);
    if (in_ < 0) die("raw tcp: accept failed");
    close(ls);
    int one = 1;
    setsockopt(out_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    setsockopt(in_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~RawTcp() {
    close(out_);
    close(in_);
  }

  double seconds(std::size_t bytes, std::size_t chunk) {
    if (wbuf_.size() != chunk) {
      wbuf_.assign(chunk, 'x');
      rbuf_.assign(chunk, 0);
    }
    return timed([&] {
      std::thread reader([&] {
        double c0 = thread_cpu_seconds();
        std::size_t got = 0;
        while (got < bytes) {
          ssize_t n = read(in_, rbuf_.data(), std::min(rbuf_.size(), bytes - got));
          if (n <= 0) die("raw tcp: read failed");
          got += static_cast<std::size_t>(n);
        }
        recv_cpu_.push_back(thread_cpu_seconds() - c0);
      });
      double c0 = thread_cpu_seconds();
      std::size_t sent = 0;
      while (sent < bytes) {
        ssize_t n = send(out_, wbuf_.data(), std::min(chunk, bytes - sent), MSG_NOSIGNAL);
        if (n <= 0) die("raw tcp: write failed");
        sent += static_cast<std::size_t>(n);
      }
      send_cpu_.push_back(thread_cpu_seconds() - c0);
      reader.join();
    });
  }
  // CPU seconds of each run's sending and receiving thread, in order.
  std::vector<double> send_cpu_, recv_cpu_;

 private:
  int out_ = -1, in_ = -1;
  std::vector<char> wbuf_, rbuf_;
};

template <class F>
F sym(void* h, const char* name) {
  auto f = reinterpret_cast<F>(dlsym(h, name));
  if (!f) die(std::string("the faker has no ") + name);
  return f;
}

struct Gl {
  void (*vertex3f)(GLfloat, GLfloat, GLfloat);
  void (*begin)(GLenum);
  void (*end)();
  void (*finish)();
  void (*bind_buffer)(GLenum, GLuint);
  void (*buffer_data)(GLenum, GLsizeiptr, const void*, GLenum);
  void (*bind_texture)(GLenum, GLuint);
  void (*tex_image_2d)(GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum, const void*);
  void (*tex_sub_image_2d)(GLenum, GLint, GLint, GLint, GLsizei, GLsizei, GLenum, GLenum,
                           const void*);
};

// The median of `reps` runs of stream() and of raw(), after one warm-up of each; the two
// alternate, so a slow drift of the machine does not favour one side.
std::pair<double, double> measure(int reps, const std::function<double()>& stream,
                                  const std::function<double()>& raw) {
  stream();
  raw();
  std::vector<double> ts, tr;
  for (int i = 0; i < reps; ++i) {
    if (i % 2) {
      ts.push_back(stream());
      tr.push_back(raw());
    } else {
      tr.push_back(raw());
      ts.push_back(stream());
    }
  }
  return {median(ts), median(tr)};
}

// CPU time per call of each side, the warm-up run left out, and what raw TCP's sending and
// receiving threads spent on the same bytes. Each side has a core of its own on an idle
// two-core machine, so the busier side bounds the rate the stream can reach there.
void print_cpu(std::vector<double> client, std::vector<double> server, std::vector<double> send,
               std::vector<double> recv, long calls, bool with_server) {
  auto per_call = [&](std::vector<double>& v) {
    if (v.size() > 1) v.erase(v.begin());
    return v.empty() ? 0.0 : median(v) * 1e9 / static_cast<double>(calls);
  };
  const double c = per_call(client), s = per_call(server);
  if (!with_server) {
    std::printf("  CPU time: client %.2f ns/call (user and kernel), %.1f M calls/s on one core\n",
                c, 1e3 / c);
    return;
  }
  std::printf(
      "  CPU time: client %.2f ns/call, server %.2f ns/call (raw tcp: send %.2f, receive "
      "%.2f ns per 24 B); on two idle cores at most %.1f M calls/s\n",
      c, s, per_call(send), per_call(recv), 1e3 / std::max(c, s));
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);
  std::string addr = opt.encode_only ? "null:" : !opt.server.empty() ? opt.server : start_server();

  setenv("CR_SPU_CHAIN", "pack", 1);
  setenv("CR_SPU_OPTIONS", ("pack.server=" + addr).c_str(), 1);
  void* h = dlopen(TESSERA_FAKER_PATH, RTLD_NOW | RTLD_GLOBAL);
  if (!h) die(dlerror());
  auto create =
      sym<GLXContext (*)(Display*, XVisualInfo*, GLXContext, Bool)>(h, "glXCreateContext");
  auto make_current = sym<Bool (*)(Display*, GLXDrawable, GLXContext)>(h, "glXMakeCurrent");
  Gl gl{};
  gl.vertex3f = sym<decltype(gl.vertex3f)>(h, "glVertex3f");
  gl.begin = sym<decltype(gl.begin)>(h, "glBegin");
  gl.end = sym<decltype(gl.end)>(h, "glEnd");
  gl.finish = sym<decltype(gl.finish)>(h, "glFinish");
  gl.bind_buffer = sym<decltype(gl.bind_buffer)>(h, "glBindBuffer");
  gl.buffer_data = sym<decltype(gl.buffer_data)>(h, "glBufferData");
  gl.bind_texture = sym<decltype(gl.bind_texture)>(h, "glBindTexture");
  gl.tex_image_2d = sym<decltype(gl.tex_image_2d)>(h, "glTexImage2D");
  gl.tex_sub_image_2d = sym<decltype(gl.tex_sub_image_2d)>(h, "glTexSubImage2D");
  // No display: the pack SPU needs none to make a context and a window of size 0.
  GLXContext ctx = create(nullptr, nullptr, nullptr, True);
  if (!ctx || !make_current(nullptr, 1, ctx)) die("cannot make a context current");
  gl.finish();

  std::printf("bench_stream: faker -> pack -> %s, median of %d runs\n",
              opt.encode_only ? "null: (--encode-only: no server, no TCP)"
                              : "loopback tcp -> crserver (chain null)",
              opt.reps);

  RawTcp raw;
  auto want = [&](const char* figure) { return opt.only.empty() || opt.only == figure; };

  // (a) immediate mode.
  const double vertex_bytes = kVertexBytes * static_cast<double>(opt.calls);
  std::vector<double> client_cpu, server_cpu;
  auto immediate = [&] {
    double c0 = process_cpu_seconds(), s0 = other_cpu_seconds(g_server.pid);
    double t = timed([&] {
      gl.begin(GL_POINTS);
      for (long i = 0; i < opt.calls; ++i) gl.vertex3f(1.0f, 2.0f, static_cast<float>(i & 7));
      gl.end();
      gl.finish();
    });
    client_cpu.push_back(process_cpu_seconds() - c0);
    server_cpu.push_back(other_cpu_seconds(g_server.pid) - s0);
    return t;
  };
  if (opt.encode_only) {
    std::vector<double> t;
    immediate();
    for (int i = 0; i < opt.reps; ++i) t.push_back(immediate());
    std::printf(
        "immediate mode, encoding only: %.1f M calls/s (no baseline, target %.0f M "
        "calls/s end to end)\n",
        static_cast<double>(opt.calls) / median(t) / 1e6, kTargetCallsPerSecond / 1e6);
    print_cpu(client_cpu, server_cpu, {}, {}, opt.calls, false);
    make_current(nullptr, 0, nullptr);
    return 0;
  }
  if (want("immediate")) {
    auto [ts, tr] = measure(opt.reps, immediate, [&] {
      return raw.seconds(static_cast<std::size_t>(vertex_bytes), kCommandBuffer);
    });
    std::printf(
        "immediate mode (glVertex3f): %.1f M calls/s (baseline %.1f M calls/s = raw tcp "
        "%.0f MB/s at 24 B/call, ratio %.2f, target %.0f M calls/s)\n",
        static_cast<double>(opt.calls) / ts / 1e6, vertex_bytes / kVertexBytes / tr / 1e6,
        vertex_bytes / tr / 1e6, tr / ts, kTargetCallsPerSecond / 1e6);
    print_cpu(client_cpu, server_cpu, raw.send_cpu_, raw.recv_cpu_, opt.calls, g_server.pid > 0);
  }

  // (b) texture uploads, each image from its own memory as a program's would be.
  if (want("textures")) {
    std::vector<std::vector<unsigned char>> images(kTextures);
    for (int i = 0; i < kTextures; ++i) images[i].assign(kTexBytes, static_cast<unsigned char>(i));
    auto textures = [&] {
      return timed([&] {
        for (int i = 0; i < kTextures; ++i) {
          GLuint name = 1 + static_cast<GLuint>(i % 2);
          gl.bind_texture(GL_TEXTURE_2D, name);
          if (i < 2) {
            gl.tex_image_2d(GL_TEXTURE_2D, 0, GL_RGBA8, kTexSide, kTexSide, 0, GL_RGBA,
                            GL_UNSIGNED_BYTE, images[i].data());
          } else {
            gl.tex_sub_image_2d(GL_TEXTURE_2D, 0, 0, 0, kTexSide, kTexSide, GL_RGBA,
                                GL_UNSIGNED_BYTE, images[i].data());
          }
        }
        gl.finish();
      });
    };
    constexpr std::size_t kTexTotal = kTexBytes * kTextures;
    auto [tt, trt] = measure(opt.reps, textures, [&] { return raw.seconds(kTexTotal, kTexBytes); });
    std::printf(
        "texture uploads (64 MiB, 2x glTexImage2D + 2x glTexSubImage2D 2048x2048 RGBA8): "
        "%.0f MB/s (baseline raw tcp %.0f MB/s in 16 MiB writes, ratio %.2f, target "
        "%.2f)\n",
        kTexTotal / tt / 1e6, kTexTotal / trt / 1e6, trt / tt, kTargetBulkRatio);
  }

  // (c) buffer uploads.
  if (want("buffers")) {
    std::vector<unsigned char> piece(kBufferPiece, 0x5a);
    gl.bind_buffer(0x8892 /* GL_ARRAY_BUFFER */, 1);
    auto buffers = [&] {
      return timed([&] {
        for (std::size_t done = 0; done < kBulkTotal; done += kBufferPiece)
          gl.buffer_data(0x8892, static_cast<GLsizeiptr>(kBufferPiece), piece.data(),
                         0x88E4 /* GL_STATIC_DRAW */);
        gl.finish();
      });
    };
    auto [tb, trb] =
        measure(opt.reps, buffers, [&] { return raw.seconds(kBulkTotal, kBufferPiece); });
    std::printf(
        "buffer uploads (64 MiB of glBufferData in 4 MiB): %.0f MB/s (baseline raw tcp "
        "%.0f MB/s in 4 MiB writes, ratio %.2f, no target)\n",
        kBulkTotal / tb / 1e6, kBulkTotal / trb / 1e6, trb / tb);
  }
  make_current(nullptr, 0, nullptr);
  return 0;
}
