// The stream's throughput: a program's calls through the faker and the pack SPU over loopback
// TCP into a real crserver whose chain is the null SPU, against raw loopback TCP measured in
// the same run (the same number of bytes through a plain socket, read and dropped by a
// thread), so machine speed cancels out of the ratio.
//   (a) immediate mode: glVertex3f calls per second, and the stream's bytes/s against raw
//   (b) bulk data: 64 MiB of uploads in 4 MiB pieces (glTexImage2D when the stream carries
//       pixels, else glBufferData), MB/s against raw
// Numbers are printed, never asserted: these machines are noisy.

#include <GL/glx.h>
#include <arpa/inet.h>
#include <dlfcn.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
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

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

[[noreturn]] void die(const std::string& m) {
  std::fprintf(stderr, "bench_stream: %s\n", m.c_str());
  std::exit(1);
}

// A crserver on a free loopback port; killed at exit.
pid_t g_server = 0;

std::string start_server(const std::string& dir) {
  std::string port_file = dir + "/port";
  g_server = fork();
  if (g_server == 0) {
    execl(TESSERA_CRSERVER_PATH, "crserver", "--listen", "tcp://127.0.0.1:0", "--chain", "null",
          "--port-file", port_file.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 200; ++i) {
    std::ifstream f(port_file);
    std::string addr;
    if (f >> addr) return addr;
    usleep(20000);
  }
  die("crserver did not start");
}

void stop_server() {
  if (g_server > 0) {
    kill(g_server, SIGTERM);
    waitpid(g_server, nullptr, 0);
  }
}

// Raw loopback TCP: `bytes` in `chunk`-sized writes, read and dropped on the other side.
double raw_tcp_seconds(std::size_t bytes, std::size_t chunk) {
  int ls = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (bind(ls, reinterpret_cast<sockaddr*>(&a), sizeof a) || listen(ls, 1) ||
      getsockname(ls, reinterpret_cast<sockaddr*>(&a), &len))
    die("raw tcp: cannot listen");
  std::thread reader([ls] {
    int c = accept(ls, nullptr, nullptr);
    std::vector<char> buf(1 << 20);
    while (read(c, buf.data(), buf.size()) > 0) {
    }
    close(c);
  });
  int s = socket(AF_INET, SOCK_STREAM, 0);
  int one = 1;
  setsockopt(s, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a)) die("raw tcp: cannot connect");
  std::vector<char> buf(chunk, 'x');
  auto t0 = Clock::now();
  std::size_t sent = 0;
  while (sent < bytes) {
    ssize_t n = write(s, buf.data(), std::min(chunk, bytes - sent));
    if (n <= 0) die("raw tcp: write failed");
    sent += static_cast<std::size_t>(n);
  }
  shutdown(s, SHUT_WR);
  reader.join();  // the time includes the last byte arriving
  double t = seconds_since(t0);
  close(s);
  close(ls);
  return t;
}

template <class F>
F sym(void* h, const char* name) {
  auto f = reinterpret_cast<F>(dlsym(h, name));
  if (!f) die(std::string("faker has no ") + name);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  long calls = argc > 1 ? std::atol(argv[1]) : 50'000'000;
  char dir_tmpl[] = "/tmp/bench_stream.XXXXXX";
  if (!mkdtemp(dir_tmpl)) die("mkdtemp failed");
  std::string addr = start_server(dir_tmpl);
  std::atexit(stop_server);

  setenv("CR_SPU_CHAIN", "pack", 1);
  setenv("CR_SPU_OPTIONS", ("pack.server=" + addr).c_str(), 1);
  void* h = dlopen(TESSERA_FAKER_PATH, RTLD_NOW | RTLD_LOCAL);
  if (!h) die(dlerror());
  auto create =
      sym<GLXContext (*)(Display*, XVisualInfo*, GLXContext, Bool)>(h, "glXCreateContext");
  auto make_current = sym<Bool (*)(Display*, GLXDrawable, GLXContext)>(h, "glXMakeCurrent");
  auto vertex3f = sym<void (*)(GLfloat, GLfloat, GLfloat)>(h, "glVertex3f");
  auto begin = sym<void (*)(GLenum)>(h, "glBegin");
  auto end = sym<void (*)()>(h, "glEnd");
  auto finish = sym<void (*)()>(h, "glFinish");
  auto buffer_data = sym<void (*)(GLenum, GLsizeiptr, const void*, GLenum)>(h, "glBufferData");
  auto bind_buffer = sym<void (*)(GLenum, GLuint)>(h, "glBindBuffer");
  // No display: the pack SPU needs none to make a context and a window of size 0.
  GLXContext ctx = create(nullptr, nullptr, nullptr, True);
  if (!ctx || !make_current(nullptr, 1, ctx)) die("cannot make a context current");

  // (a) immediate mode. glVertex3f is 24 bytes on the wire (8 header + 12, padded).
  constexpr double kVertexBytes = 24;
  finish();
  auto t0 = Clock::now();
  begin(GL_POINTS);
  for (long i = 0; i < calls; ++i) vertex3f(1.0f, 2.0f, static_cast<float>(i & 7));
  end();
  finish();  // a round trip: the server has decoded every call
  double ts = seconds_since(t0);
  double bytes = kVertexBytes * static_cast<double>(calls);
  double tr = raw_tcp_seconds(static_cast<std::size_t>(bytes), 1 << 20);
  std::printf("immediate mode: %ld glVertex3f in %.3f s = %.1f M calls/s (%.0f MB/s on the wire)\n",
              calls, ts, calls / ts / 1e6, bytes / ts / 1e6);
  std::printf("raw loopback tcp, same bytes: %.3f s = %.0f MB/s\n", tr, bytes / tr / 1e6);
  std::printf("ratio stream/raw (bytes per second): %.2f (target for calls/s: >= 100 M)\n",
              tr / ts);

  // (b) bulk data: 16 uploads of 4 MiB straight from the program's memory.
  constexpr std::size_t kPiece = 4u << 20, kTotal = 64u << 20;
  std::vector<unsigned char> data(kPiece, 0x5a);
  bind_buffer(0x8892 /* GL_ARRAY_BUFFER */, 1);
  finish();
  t0 = Clock::now();
  for (std::size_t done = 0; done < kTotal; done += kPiece)
    buffer_data(0x8892, static_cast<GLsizeiptr>(kPiece), data.data(), 0x88E4 /* STATIC_DRAW */);
  finish();
  double tb = seconds_since(t0);
  double trb = raw_tcp_seconds(kTotal, kPiece);
  std::printf("bulk: 64 MiB of glBufferData in %.3f s = %.0f MB/s\n", tb, kTotal / tb / 1e6);
  std::printf("raw loopback tcp, 64 MiB in 4 MiB writes: %.3f s = %.0f MB/s\n", trb,
              kTotal / trb / 1e6);
  std::printf("ratio stream/raw (bulk): %.2f (target >= 0.80)\n", trb / tb);
  make_current(nullptr, 0, nullptr);
  return 0;
}
