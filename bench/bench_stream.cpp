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
// --encrypt runs the same figures over the encrypted channel (pack.encrypt=on, the server
// with a secret file), and adds a second baseline: raw TCP whose writes are sealed and
// opened with the channel's cipher (XChaCha20-Poly1305), which is what encryption itself
// costs on this path; the ratio of the two baselines is that cost, measured in the same run.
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
#include <sodium.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/uio.h>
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
  bool encrypt = false;
  std::string server;  // a running server instead of our own (for profiling it)
  std::string only;    // one figure: immediate, textures or buffers
};

[[noreturn]] void usage(const char* argv0, int status) {
  std::fprintf(status ? stderr : stdout,
               "usage: %s [--calls N] [--reps R] [--encode-only | --server ADDR | --encrypt]\n"
               "          [--only FIGURE]\n"
               "  --calls N      glVertex3f calls per immediate-mode run (default 20000000)\n"
               "  --reps R       timed runs of each figure, after one warm-up (default 5)\n"
               "  --encode-only  the client side alone: the stream goes to null:, no server\n"
               "  --server ADDR  use a running crserver (its chain should be null) instead of\n"
               "                 starting one; no server CPU time is reported then\n"
               "  --encrypt      the stream over the encrypted channel (a secret file for both\n"
               "                 sides, pack.encrypt=on), against raw tcp plain and sealed\n"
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
    } else if (!std::strcmp(argv[i], "--encrypt")) {
      o.encrypt = true;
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
  if (o.calls <= 0 || o.reps <= 0 || (o.encode_only && !o.server.empty()) ||
      (o.encrypt && (o.encode_only || !o.server.empty())))
    usage(argv[0], 2);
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
  std::string secret_file;  // with --encrypt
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
    unlink((g_server.dir + "/secret").c_str());
    rmdir(g_server.dir.c_str());
    g_server.dir.clear();
  }
}

std::string start_server(bool with_secret) {
  char tmpl[] = "/tmp/bench_stream.XXXXXX";
  if (!mkdtemp(tmpl)) die("mkdtemp failed");
  g_server.dir = tmpl;
  std::atexit(stop_server);
  std::string port_file = g_server.dir + "/port";
  if (with_secret) {
    // The owner's alone, as read_secret_file requires.
    g_server.secret_file = g_server.dir + "/secret";
    unsigned char key[32];
    randombytes_buf(key, sizeof key);
    std::ofstream(g_server.secret_file, std::ios::binary)
        .write(reinterpret_cast<const char*>(key), sizeof key);
    chmod(g_server.secret_file.c_str(), 0600);
  }
  pid_t parent = getpid();
  g_server.pid = fork();
  if (g_server.pid < 0) die("fork failed");
  if (g_server.pid == 0) {
    // Goes with the benchmark even when it is killed.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);
    if (with_secret) {
      execl(TESSERA_CRSERVER_PATH, "crserver", "--listen", "tcp://127.0.0.1:0", "--chain", "null",
            "--port-file", port_file.c_str(), "--secret-file", g_server.secret_file.c_str(),
            static_cast<char*>(nullptr));
    } else {
      execl(TESSERA_CRSERVER_PATH, "crserver", "--listen", "tcp://127.0.0.1:0", "--chain", "null",
            "--port-file", port_file.c_str(), static_cast<char*>(nullptr));
    }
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
// the reader has the last byte. Sealed, every write is XChaCha20-Poly1305 ciphertext of the
// chunk (encrypted from the buffer into a second one, as a connection encrypts a single-part
// message) followed by its tag, and the reader checks and decrypts each chunk in place.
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

  double seconds(std::size_t bytes, std::size_t chunk, bool sealed = false) {
    if (wbuf_.size() != chunk) {
      wbuf_.assign(chunk, 'x');
      rbuf_.assign(chunk + kTag, 0);
      cbuf_.assign(chunk + kTag, 0);
    }
    if (sealed) return sealed_seconds(bytes, chunk);
    return timed([&] {
      std::thread reader([&] {
        double c0 = thread_cpu_seconds();
        std::size_t got = 0;
        while (got < bytes) {
          ssize_t n = read(in_, rbuf_.data(), std::min(chunk, bytes - got));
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
  static constexpr std::size_t kTag = crypto_aead_xchacha20poly1305_ietf_ABYTES;

  double sealed_seconds(std::size_t bytes, std::size_t chunk) {
    unsigned char key[crypto_aead_xchacha20poly1305_ietf_KEYBYTES];
    randombytes_buf(key, sizeof key);
    auto nonce = [](std::uint64_t i) {
      std::array<unsigned char, crypto_aead_xchacha20poly1305_ietf_NPUBBYTES> n{};
      std::memcpy(n.data(), &i, sizeof i);
      return n;
    };
    return timed([&] {
      std::thread reader([&] {
        std::uint64_t seq = 0;
        for (std::size_t got = 0; got < bytes;) {
          const std::size_t n = std::min(chunk, bytes - got);
          for (std::size_t have = 0; have < n + kTag;) {
            ssize_t r = read(in_, rbuf_.data() + have, n + kTag - have);
            if (r <= 0) die("raw tcp: read failed");
            have += static_cast<std::size_t>(r);
          }
          auto iv = nonce(++seq);
          if (crypto_aead_xchacha20poly1305_ietf_decrypt_detached(rbuf_.data(), nullptr,
                                                                  rbuf_.data(), n, rbuf_.data() + n,
                                                                  nullptr, 0, iv.data(), key) != 0)
            die("raw tcp: a sealed chunk failed authentication");
          got += n;
        }
      });
      std::uint64_t seq = 0;
      for (std::size_t sent = 0; sent < bytes;) {
        const std::size_t n = std::min(chunk, bytes - sent);
        auto iv = nonce(++seq);
        crypto_aead_xchacha20poly1305_ietf_encrypt_detached(
            cbuf_.data(), cbuf_.data() + n, nullptr,
            reinterpret_cast<const unsigned char*>(wbuf_.data()), n, nullptr, 0, nullptr, iv.data(),
            key);
        for (std::size_t done = 0; done < n + kTag;) {
          ssize_t w = send(out_, cbuf_.data() + done, n + kTag - done, MSG_NOSIGNAL);
          if (w <= 0) die("raw tcp: write failed");
          done += static_cast<std::size_t>(w);
        }
        sent += n;
      }
      reader.join();
    });
  }

  int out_ = -1, in_ = -1;
  std::vector<char> wbuf_;
  std::vector<unsigned char> rbuf_, cbuf_;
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

// The median of `reps` runs of each of `runs` (the stream, raw tcp, with --encrypt sealed raw
// tcp), after one warm-up of each; they take turns, in an order that rotates each time, so
// a slow drift of the machine does not favour one.
std::vector<double> measure_all(int reps, const std::vector<std::function<double()>>& runs) {
  for (const auto& run : runs) run();
  std::vector<std::vector<double>> t(runs.size());
  for (int i = 0; i < reps; ++i) {
    for (std::size_t k = 0; k < runs.size(); ++k) {
      std::size_t j = (k + static_cast<std::size_t>(i)) % runs.size();
      t[j].push_back(runs[j]());
    }
  }
  std::vector<double> out;
  for (auto& v : t) out.push_back(median(v));
  return out;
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
  if (sodium_init() < 0) die("libsodium could not be initialised");
  std::string addr = opt.encode_only       ? "null:"
                     : !opt.server.empty() ? opt.server
                                           : start_server(opt.encrypt);

  setenv("CR_SPU_CHAIN", "pack", 1);
  std::string pack_options = "pack.server=" + addr;
  // On loopback `auto` would leave the channel plain: it has to be asked for.
  if (opt.encrypt) pack_options += ";pack.secret_file=" + g_server.secret_file + ";pack.encrypt=on";
  setenv("CR_SPU_OPTIONS", pack_options.c_str(), 1);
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
              : opt.encrypt   ? "loopback tcp, encrypted channel -> crserver (chain null)"
                              : "loopback tcp -> crserver (chain null)",
              opt.reps);

  RawTcp raw;
  auto want = [&](const char* figure) { return opt.only.empty() || opt.only == figure; };
  // The stream and raw tcp, and with --encrypt raw tcp sealed: medians in that order.
  auto figure = [&](const std::function<double()>& stream, std::size_t bytes, std::size_t chunk) {
    std::vector<std::function<double()>> runs = {stream, [&] { return raw.seconds(bytes, chunk); }};
    if (opt.encrypt) runs.push_back([&] { return raw.seconds(bytes, chunk, true); });
    auto m = measure_all(opt.reps, runs);
    if (m.size() < 3) m.push_back(0);
    return m;
  };
  // What encryption costs raw tcp, in the same run, and how near the stream comes to that.
  auto sealed_note = [&](double bytes, double t_stream, double t_raw, double t_sealed) {
    if (!opt.encrypt) return;
    std::printf(
        "  raw tcp sealed with XChaCha20-Poly1305 the same way: %.0f MB/s (ratio to plain raw "
        "tcp %.2f); the encrypted stream against it: ratio %.2f\n",
        bytes / t_sealed / 1e6, t_raw / t_sealed, t_sealed / t_stream);
  };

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
    auto m = figure(immediate, static_cast<std::size_t>(vertex_bytes), kCommandBuffer);
    const double ts = m[0], tr = m[1];
    std::printf(
        "immediate mode (glVertex3f)%s: %.1f M calls/s (baseline %.1f M calls/s = raw tcp "
        "%.0f MB/s at 24 B/call%s, ratio %.2f, target %.0f M calls/s)\n",
        opt.encrypt ? ", encrypted" : "", static_cast<double>(opt.calls) / ts / 1e6,
        vertex_bytes / kVertexBytes / tr / 1e6, vertex_bytes / tr / 1e6,
        opt.encrypt ? " (the stream: 24 B/call and a 16 B tag per 1 MiB buffer)" : "", tr / ts,
        kTargetCallsPerSecond / 1e6);
    sealed_note(vertex_bytes, ts, tr, m[2]);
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
    auto m = figure(textures, kTexTotal, kTexBytes);
    const double tt = m[0], trt = m[1];
    std::printf(
        "texture uploads (64 MiB, 2x glTexImage2D + 2x glTexSubImage2D 2048x2048 RGBA8)%s: "
        "%.0f MB/s (baseline raw tcp %.0f MB/s in 16 MiB writes, ratio %.2f, target "
        "%.2f)\n",
        opt.encrypt ? ", encrypted" : "", kTexTotal / tt / 1e6, kTexTotal / trt / 1e6, trt / tt,
        kTargetBulkRatio);
    sealed_note(kTexTotal, tt, trt, m[2]);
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
    auto m = figure(buffers, kBulkTotal, kBufferPiece);
    const double tb = m[0], trb = m[1];
    std::printf(
        "buffer uploads (64 MiB of glBufferData in 4 MiB)%s: %.0f MB/s (baseline raw tcp "
        "%.0f MB/s in 4 MiB writes, ratio %.2f, no target)\n",
        opt.encrypt ? ", encrypted" : "", kBulkTotal / tb / 1e6, kBulkTotal / trb / 1e6, trb / tb);
    sealed_note(kBulkTotal, tb, trb, m[2]);
  }
  make_current(nullptr, 0, nullptr);
  return 0;
}
