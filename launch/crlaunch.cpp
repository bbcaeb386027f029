// crlaunch: runs a program on the wall a configuration file describes (docs/config.md).
//
//   crlaunch CONFIG [--frames N] [--out DIR] [--dry-run] [--spu-dir DIR]
//            [--ready-timeout SECONDS] [--ssh COMMAND] -- PROGRAM ARGS...
//
// Starts the configured crservers (here, or on their hosts over ssh with the same paths),
// waits until each accepts clients, runs the program under the faker with the configured
// chain (N copies for a parallel program, told CR_RANK and CR_SIZE), stops the servers and
// returns the program's exit status. Whatever ends the run (the program, Ctrl-C, a crashed
// program or server), every process it started is stopped before it returns.

#include <fcntl.h>
#include <link.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "tessera/config/config.h"
#include "tessera/text.h"
#include "wall.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using tessera::config::Config;
using tessera::config::Server;
using tessera::config::Transport;

const char* kUsage =
    "usage: crlaunch CONFIG [--frames N] [--out DIR] [--dry-run] [--spu-dir DIR]\n"
    "                [--ready-timeout SECONDS] [--ssh COMMAND] -- PROGRAM ARGS...\n"
    "  CONFIG             the configuration file (docs/config.md)        env CR_CONFIG\n"
    "  --frames N         end the program after its Nth frame (swap)     env CR_FRAMES\n"
    "  --out DIR          frames go to DIR/frames, logs to DIR/logs; after the run the\n"
    "                     last frame of the wall is DIR/wall.png          env CR_OUT\n"
    "  --dry-run          print the commands and environment, run nothing env CR_DRY_RUN=1\n"
    "  --spu-dir DIR      the SPU modules (default: the config's, else build/lib/spu)\n"
    "                                                                    env CR_SPU_DIR\n"
    "  --ready-timeout S  how long servers may take to start (default 30) env CR_READY_TIMEOUT\n"
    "  --ssh COMMAND      how to reach other hosts (default \"ssh -o BatchMode=yes\")\n"
    "                                                                    env CR_SSH\n"
    "Exit status: the program's (128+N if signal N ended it); 1 if a server failed; 2 for a\n"
    "bad argument or configuration.\n";

constexpr int kExitTrouble = 1;
constexpr int kExitUsage = 2;

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr, "crlaunch: %s\n%s", message.c_str(), kUsage);
  std::exit(kExitUsage);
}

void say(const std::string& message) {
  std::fprintf(stderr, "crlaunch: %s\n", message.c_str());
}

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

// Shell quoting, for --dry-run and for commands run over ssh.
std::string quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789_-+=./:,@%") == std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string quote_all(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : " ") + quote(s);
  return out;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    int sig = WTERMSIG(status);
    return "killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  }
  return "status " + std::to_string(status);
}

int exit_code(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return kExitTrouble;
}

std::string tail(const std::string& path, int lines) {
  std::ifstream in(path);
  std::vector<std::string> all;
  for (std::string l; std::getline(in, l);) all.push_back(l);
  std::string out;
  for (std::size_t i = all.size() > std::size_t(lines) ? all.size() - lines : 0; i < all.size();
       ++i)
    out += "  | " + all[i] + "\n";
  return out.empty() ? "  (empty)\n" : out;
}

// The build tree crlaunch belongs to: bin/crlaunch -> bin/crserver, lib/libcrfaker.so.
std::string self_dir() {
  char buf[PATH_MAX];
  ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  return fs::path(buf).parent_path().string();
}

struct Options {
  std::string config;
  long frames = 0;
  std::string out;
  bool dry_run = false;
  std::string spu_dir;
  double ready_timeout = 30;
  std::vector<std::string> ssh;
  std::vector<std::string> program;
};

long parse_long(const std::string& what, const std::string& v, long lo, long hi) {
  char* end = nullptr;
  errno = 0;
  long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || errno || n < lo || n > hi)
    usage(what + " wants a whole number " + std::to_string(lo) + ".." + std::to_string(hi) +
          ", got '" + v + "'");
  return n;
}

Options parse_args(int argc, char** argv) {
  Options o;
  // The environment first; flags given on the command line replace it.
  o.config = env_or("CR_CONFIG", "");
  if (std::string f = env_or("CR_FRAMES", ""); !f.empty())
    o.frames = parse_long("CR_FRAMES", f, 1, LONG_MAX);
  o.out = env_or("CR_OUT", "");
  std::string dry = env_or("CR_DRY_RUN", "");
  o.dry_run = !dry.empty() && dry != "0";
  o.spu_dir = env_or("CR_SPU_DIR", "");
  std::string timeout = env_or("CR_READY_TIMEOUT", "");
  if (!timeout.empty()) o.ready_timeout = parse_long("CR_READY_TIMEOUT", timeout, 1, 86400);
  std::string ssh = env_or("CR_SSH", "ssh -o BatchMode=yes");
  bool have_config_arg = false;
  int i = 1;
  for (; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--") {
      ++i;
      break;
    } else if (a == "--frames") {
      o.frames = parse_long("--frames", value(), 1, LONG_MAX);
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--dry-run") {
      o.dry_run = true;
    } else if (a == "--spu-dir") {
      o.spu_dir = value();
    } else if (a == "--ready-timeout") {
      o.ready_timeout = parse_long("--ready-timeout", value(), 1, 86400);
    } else if (a == "--ssh") {
      ssh = value();
    } else if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown flag '" + a + "'");
    } else if (!have_config_arg) {
      o.config = a;
      have_config_arg = true;
    } else {
      usage("unexpected '" + a + "' (the program goes after --)");
    }
  }
  for (; i < argc; ++i) o.program.push_back(argv[i]);
  if (o.config.empty()) usage("which configuration? (CONFIG, or CR_CONFIG)");
  if (o.program.empty()) usage("no program to run (give it after --)");
  o.ssh = tessera::split(ssh, ' ');
  if (o.ssh.empty()) usage("--ssh is empty");
  return o;
}

// One process crlaunch started.
struct Child {
  std::string what;
  pid_t pid = -1;
  bool running = false;
  int status = 0;
};

struct ServerRun {
  const Server* config = nullptr;
  Child child;
  std::string log;
  std::string port_file;
  int stdin_pipe = -1;   // remote: closing it stops the server
  int stdout_pipe = -1;  // remote: where the "ready" line comes
  std::string buffered;
  std::string address;  // for clients, once ready
  bool ready = false;
  std::vector<std::string> argv;
};

class Launcher {
 public:
  Launcher(Options o, Config c) : o_(std::move(o)), c_(std::move(c)) {}
  int run();

 private:
  void plan();
  int dry_run();
  bool start_servers();
  bool wait_ready();
  bool start_programs();
  int supervise();
  void signal_programs(int sig);
  void stop_servers();
  void reap();
  bool wait_signal(int ms, int* sig);
  void report_outputs();
  void plot_perf(const std::vector<std::string>& files);
  std::vector<std::string> program_env(int rank);
  pid_t spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env,
              pid_t group, int death_signal, int in_fd, int out_fd, int err_fd);

  Options o_;
  Config c_;
  std::string bin_, faker_, crserver_, run_dir_, log_dir_, config_abs_;
  std::vector<ServerRun> servers_;
  std::vector<Child> programs_;
  pid_t program_group_ = 0;
  sigset_t old_mask_{};
  sigset_t handled_{};
  bool interrupted_ = false;
  int interrupt_signal_ = 0;
  bool server_failed_ = false;
  bool gave_terminal_ = false;
};

void Launcher::plan() {
  bin_ = self_dir();
  crserver_ = bin_ + "/crserver";
  faker_ = fs::path(bin_ + "/../lib/libcrfaker.so").lexically_normal().string();
  config_abs_ = fs::absolute(o_.config).lexically_normal().string();
  for (const Server& s : c_.servers) {
    ServerRun r;
    r.config = &s;
    r.child.what = "server '" + s.name + "'";
    servers_.push_back(std::move(r));
  }
}

// Runs in the child between fork and exec: only async-signal-safe calls.
pid_t Launcher::spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env,
                      pid_t group, int death_signal, int in_fd, int out_fd, int err_fd) {
  std::vector<char*> args, envp;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  for (const std::string& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  pid_t parent = getpid();
  std::fflush(nullptr);
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    setpgid(0, group);
    prctl(PR_SET_PDEATHSIG, death_signal);
    // crlaunch died between fork and prctl: the signal will never come.
    if (getppid() != parent) _exit(127);
    if (in_fd >= 0) dup2(in_fd, 0);
    if (out_fd >= 0) dup2(out_fd, 1);
    if (err_fd >= 0) dup2(err_fd, 2);
    sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
    environ = envp.data();
    execvp(args[0], args.data());
    const char* why = strerror(errno);
    const char* parts[] = {"crlaunch: cannot run ", args[0], ": ", why, "\n"};
    for (const char* p : parts) {
      ssize_t ignored = write(2, p, strlen(p));
      (void)ignored;
    }
    _exit(127);
  }
  // Also here, so a signal sent to the group right after fork finds it.
  setpgid(pid, group ? group : pid);
  return pid;
}

std::vector<std::string> current_env() {
  std::vector<std::string> out;
  for (char** e = environ; *e; ++e) out.push_back(*e);
  return out;
}

void set_env(std::vector<std::string>* env, const std::string& name, const std::string& value) {
  std::string prefix = name + "=";
  for (std::string& e : *env) {
    if (e.compare(0, prefix.size(), prefix) == 0) {
      e = prefix + value;
      return;
    }
  }
  env->push_back(prefix + value);
}

void unset_env(std::vector<std::string>* env, const std::string& name) {
  std::string prefix = name + "=";
  std::erase_if(*env,
                [&](const std::string& e) { return e.compare(0, prefix.size(), prefix) == 0; });
}

// In a sanitizer build (docs/hardening.md) the faker needs the sanitizer's runtime, which a
// program not built with it lacks, and ASan must come before every other library of the
// program: the runtime crlaunch itself runs with goes first in the program's LD_PRELOAD.
std::string sanitizer_runtime() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  std::string found;
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* data) {
        std::string_view name = info->dlpi_name ? info->dlpi_name : "";
        std::string_view base = name.substr(name.rfind('/') + 1);
        if (!base.starts_with("libasan.so") && !base.starts_with("libtsan.so")) return 0;
        *static_cast<std::string*>(data) = std::string(name);
        return 1;
      },
      &found);
  return found;
#else
  return "";
#endif
}

// What the program is given on top of crlaunch's own environment.
std::vector<std::pair<std::string, std::string>> program_vars(const Options& o, const Config& c,
                                                              const std::string& faker,
                                                              const std::vector<std::string>& addrs,
                                                              int rank) {
  std::vector<tessera::ChainEntry> chain =
      tessera::config::chain_for_rank(c.application.chain, rank, c.application.processes);
  if (!c.servers.empty()) {
    for (const auto& [k, v] : tessera::config::terminal_options(c, addrs))
      chain.back().settings[k] = v;
  }
  std::vector<std::string> names, items;
  for (std::size_t i = 0; i < chain.size(); ++i) {
    names.push_back(chain[i].name);
    for (const auto& [k, v] : chain[i].settings)
      items.push_back(std::to_string(i) + "." + k + "=" + v);
  }
  std::vector<std::pair<std::string, std::string>> vars;
  std::string preload = env_or("LD_PRELOAD", "");
  preload = preload.empty() ? faker : faker + ":" + preload;
  if (std::string rt = sanitizer_runtime(); !rt.empty()) preload = rt + ":" + preload;
  vars.emplace_back("LD_PRELOAD", preload);
  vars.emplace_back("CR_SPU_CHAIN", tessera::join(names, ","));
  vars.emplace_back("CR_SPU_OPTIONS", tessera::join(items, ";"));
  vars.emplace_back("CR_SPU_DIR", c.global.spu_dir);
  // Besides LD_PRELOAD, the faker as glvnd's GLX and EGL vendor (docs/architecture.md, "How
  // programs reach the faker"): calls that reach glvnd's libGLX or libEGL (a libGL opened by its
  // full path) come to the faker too. Only for a chain that ends at servers: one that draws
  // with the system's GL (passthrough) would be sent back into itself.
  std::error_code ec;
  const fs::path glvnd = fs::path(faker).parent_path() / "glvnd";
  if (!c.servers.empty() && fs::exists(glvnd / "libGLX_tessera.so.0", ec)) {
    std::string lib_path = env_or("LD_LIBRARY_PATH", "");
    vars.emplace_back("LD_LIBRARY_PATH",
                      lib_path.empty() ? glvnd.string() : glvnd.string() + ":" + lib_path);
    vars.emplace_back("__GLX_VENDOR_LIBRARY_NAME", "tessera");
    vars.emplace_back("__EGL_VENDOR_LIBRARY_FILENAMES",
                      (glvnd / "egl_vendor.d" / "50_tessera.json").string());
  }
  if (!c.global.log_level.empty()) vars.emplace_back("CR_LOG_LEVEL", c.global.log_level);
  vars.emplace_back("CR_RANK", std::to_string(rank));
  vars.emplace_back("CR_SIZE", std::to_string(c.application.processes));
  if (o.frames) vars.emplace_back("CR_FRAMES", std::to_string(o.frames));
  return vars;
}

std::vector<std::string> Launcher::program_env(int rank) {
  std::vector<std::string> addrs;
  for (const ServerRun& s : servers_) addrs.push_back(s.address);
  std::vector<std::string> env = current_env();
  // crlaunch's own settings mean nothing to the program (CR_FRAMES is set again below when
  // it applies).
  for (const char* v :
       {"CR_CONFIG", "CR_OUT", "CR_DRY_RUN", "CR_READY_TIMEOUT", "CR_SSH", "CR_FRAMES"})
    unset_env(&env, v);
  for (const auto& [k, v] : program_vars(o_, c_, faker_, addrs, rank)) set_env(&env, k, v);
  return env;
}

// The server's command line: crserver --config on this machine, or a shell script run over
// ssh that starts it in the same directory, reports its address on stdout once it listens,
// and stops it when ssh's stdin closes (crlaunch ended, however it ended). A signal to the
// script (crlaunch stopping a local ssh stand-in's process group) waits for the server to
// end before the script does, so that crlaunch, which waits for the script, never ends with
// the server still running (integration.launch_examples saw one left behind under load).
std::vector<std::string> server_argv(const Options& o, const Config& c, const Server& s,
                                     const std::string& crserver, const std::string& config,
                                     const std::string& port_file) {
  std::vector<std::string> argv = {crserver,      "--config", config,      "--name",        s.name,
                                   "--port-file", port_file,  "--spu-dir", c.global.spu_dir};
  if (!o.out.empty()) {
    argv.push_back("--out");
    argv.push_back(fs::absolute(o.out).lexically_normal().string());
  }
  if (s.local) return argv;
  std::string cwd = fs::current_path().string();
  std::string pf = quote(port_file);
  std::string script = "cd " + quote(cwd) + " || exit 1; mkdir -p " +
                       quote(fs::path(port_file).parent_path().string()) + " || exit 1; rm -f " +
                       pf + "; exec 3<&0; " + quote_all(argv) +
                       " </dev/null 1>&2 & p=$!; trap 'kill $p 2>/dev/null; wait $p; exit 143' "
                       "TERM HUP INT; (read _; kill $p 2>/dev/null) <&3 & w=$!; "
                       "while [ ! -s " +
                       pf + " ]; do kill -0 $p 2>/dev/null || break; sleep 0.1; done; [ -s " + pf +
                       " ] && echo \"TESSERA-READY $(cat " + pf +
                       ")\"; wait $p; s=$?; kill $w 2>/dev/null; exit $s";
  std::vector<std::string> ssh = o.ssh;
  ssh.push_back(s.host);
  ssh.push_back(script);
  return ssh;
}

int Launcher::dry_run() {
  std::string run = "<run-dir>";
  std::printf("# configuration %s: %zu server%s, %s\n", config_abs_.c_str(), c_.servers.size(),
              c_.servers.size() == 1 ? "" : "s",
              c_.is_wall()
                  ? ("a " + std::to_string(c_.mural.width) + "x" + std::to_string(c_.mural.height) +
                     " mural of " + std::to_string(c_.mural.tiles.size()) + " tiles")
                        .c_str()
                  : "no mural");
  std::vector<std::string> addrs;
  for (const ServerRun& r : servers_) {
    const Server& s = *r.config;
    std::string addr = s.client_address();
    if (s.transport == Transport::kTcp && s.port == 0) {
      addr = "tcp://" + std::string(s.local ? "127.0.0.1" : s.host) + ":<port of " + s.name + ">";
    }
    addrs.push_back(addr);
    std::vector<std::string> chain;
    for (const tessera::ChainEntry& e : s.chain) {
      std::vector<std::string> opts;
      for (const auto& [k, v] : e.settings) opts.push_back(k + "=" + v);
      chain.push_back(e.name + (opts.empty() ? "" : "(" + tessera::join(opts, ", ") + ")"));
    }
    if (s.transport == Transport::kFile) {
      std::printf("\n# server %s: a recording, %s (nothing to start)\n", s.name.c_str(),
                  s.path.c_str());
      continue;
    }
    std::printf("\n# server %s, %s, listens on %s\n# chain: %s\n", s.name.c_str(),
                s.local ? "on this machine" : ("on " + s.host + " over ssh").c_str(),
                s.listen_address().c_str(), tessera::join(chain, " -> ").c_str());
    std::printf("%s\n", quote_all(server_argv(o_, c_, s, crserver_, config_abs_,
                                              run + "/" + s.name + ".port"))
                            .c_str());
  }
  for (int rank = 0; rank < c_.application.processes; ++rank) {
    std::printf("\n# program, rank %d of %d\nenv", rank, c_.application.processes);
    for (const auto& [k, v] : program_vars(o_, c_, faker_, addrs, rank))
      std::printf(" \\\n  %s", quote(k + "=" + v).c_str());
    std::printf(" \\\n  %s\n", quote_all(o_.program).c_str());
  }
  if (!o_.out.empty()) {
    std::printf("\n# afterwards: %s/wall.png from the last frame in %s/frames\n", o_.out.c_str(),
                o_.out.c_str());
  }
  return 0;
}

bool Launcher::start_servers() {
  for (ServerRun& r : servers_) {
    const Server& s = *r.config;
    if (s.transport == Transport::kFile) {
      r.address = s.client_address();
      r.ready = true;
      continue;
    }
    r.port_file = run_dir_ + "/" + s.name + ".port";
    r.log = log_dir_ + "/server-" + s.name + ".log";
    r.argv = server_argv(o_, c_, s, crserver_, config_abs_, r.port_file);
    int log = open(r.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log < 0) {
      say("cannot write " + r.log + ": " + strerror(errno));
      return false;
    }
    int in = open("/dev/null", O_RDONLY | O_CLOEXEC);
    int out = log;
    int to_child[2] = {-1, -1}, from_child[2] = {-1, -1};
    if (!s.local) {
      if (pipe2(to_child, O_CLOEXEC) != 0 || pipe2(from_child, O_CLOEXEC) != 0) {
        say(std::string("pipe: ") + strerror(errno));
        return false;
      }
      close(in);
      in = to_child[0];
      out = from_child[1];
    }
    r.child.pid = spawn(r.argv, current_env(), 0, SIGKILL, in, out, log);
    close(in);
    close(log);
    if (!s.local) {
      close(from_child[1]);
      r.stdin_pipe = to_child[1];
      r.stdout_pipe = from_child[0];
      fcntl(r.stdout_pipe, F_SETFL, O_NONBLOCK);
    }
    if (r.child.pid < 0) {
      say("cannot start " + r.child.what + ": " + strerror(errno));
      return false;
    }
    r.child.running = true;
  }
  return true;
}

void Launcher::reap() {
  for (;;) {
    int status = 0;
    pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid <= 0) return;
    auto done = [&](Child& c) {
      if (c.pid != pid || !c.running) return false;
      c.running = false;
      c.status = status;
      return true;
    };
    bool known = false;
    for (ServerRun& s : servers_) known = known || done(s.child);
    for (Child& p : programs_) known = known || done(p);
    // Anything else is a process the program left behind and we adopted (child subreaper).
  }
}

// Waits up to `ms` for a signal crlaunch handles; SIGCHLD only wakes it up.
bool Launcher::wait_signal(int ms, int* sig) {
  timespec ts{ms / 1000, (ms % 1000) * 1000000L};
  int got = sigtimedwait(&handled_, nullptr, &ts);
  reap();
  if (got == SIGINT || got == SIGTERM || got == SIGHUP) {
    *sig = got;
    return true;
  }
  return false;
}

// The address clients use, from what crserver reported it listens on.
std::string client_address(const Server& s, const std::string& listening) {
  if (s.transport != Transport::kTcp) return s.client_address();
  Server copy = s;
  std::size_t colon = listening.rfind(':');
  copy.port = colon == std::string::npos ? 0 : std::atoi(listening.c_str() + colon + 1);
  return copy.client_address();
}

bool Launcher::wait_ready() {
  auto deadline = Clock::now() + std::chrono::seconds(long(o_.ready_timeout));
  for (;;) {
    bool all = true;
    for (ServerRun& r : servers_) {
      if (r.ready) continue;
      std::string listening;
      if (r.config->local) {
        // crserver renames the file into place, so a line that is there is whole.
        std::ifstream in(r.port_file);
        std::getline(in, listening);
      } else {
        char buf[512];
        ssize_t n;
        while ((n = read(r.stdout_pipe, buf, sizeof buf)) > 0) r.buffered.append(buf, n);
        std::size_t at = r.buffered.find("TESSERA-READY ");
        std::size_t nl = at == std::string::npos ? at : r.buffered.find('\n', at);
        if (nl != std::string::npos)
          listening = tessera::trim(r.buffered.substr(at + 14, nl - at - 14));
      }
      if (!listening.empty()) {
        r.address = client_address(*r.config, listening);
        r.ready = true;
        say(r.child.what + " is ready on " + r.address + " (log " + r.log + ")");
        continue;
      }
      if (!r.child.running) {
        server_failed_ = true;
        say(r.child.what + " ended before it was ready (" + describe_status(r.child.status) +
            "); the end of " + r.log + ":\n" + tail(r.log, 12));
        return false;
      }
      all = false;
    }
    if (all) return true;
    if (Clock::now() > deadline) {
      for (ServerRun& r : servers_) {
        if (r.ready) continue;
        say(r.child.what + " is not ready after " + std::to_string(long(o_.ready_timeout)) +
            " s (--ready-timeout); the end of " + r.log + ":\n" + tail(r.log, 12));
      }
      server_failed_ = true;
      return false;
    }
    int sig = 0;
    if (wait_signal(100, &sig)) {
      interrupted_ = true;
      interrupt_signal_ = sig;
      say(std::string("interrupted (") + strsignal(sig) + ") while the servers were starting");
      return false;
    }
  }
}

bool Launcher::start_programs() {
  int n = c_.application.processes;
  for (int rank = 0; rank < n; ++rank) {
    Child p;
    p.what = n == 1 ? "the program" : "rank " + std::to_string(rank);
    p.pid = spawn(o_.program, program_env(rank), program_group_, SIGTERM, -1, -1, -1);
    if (p.pid < 0) {
      say("cannot start " + p.what + ": " + strerror(errno));
      return false;
    }
    p.running = true;
    if (rank == 0) {
      program_group_ = p.pid;
      // The program gets the terminal, as it would run without crlaunch: Ctrl-C goes to it,
      // and it may read the keyboard.
      if (isatty(0) && tcgetpgrp(0) == getpgrp()) {
        gave_terminal_ = true;
        tcsetpgrp(0, program_group_);
      }
    }
    programs_.push_back(p);
  }
  return true;
}

void Launcher::signal_programs(int sig) {
  if (program_group_ > 0) kill(-program_group_, sig);
  for (const Child& p : programs_) {
    if (p.running) kill(p.pid, sig);
  }
}

int Launcher::supervise() {
  std::optional<Clock::time_point> kill_at;
  auto stop = [&](int sig) {
    signal_programs(sig);
    if (!kill_at) kill_at = Clock::now() + std::chrono::seconds(5);
  };
  std::vector<bool> noted(servers_.size(), false);
  std::vector<bool> rank_noted(programs_.size(), false);
  for (;;) {
    bool running = false;
    for (const Child& p : programs_) running = running || p.running;
    if (!running) break;
    for (std::size_t i = 0; i < servers_.size(); ++i) {
      ServerRun& r = servers_[i];
      if (r.child.pid > 0 && !r.child.running && !noted[i]) {
        noted[i] = true;
        server_failed_ = true;
        say(r.child.what + " ended during the run (" + describe_status(r.child.status) +
            "); stopping the program. The end of " + r.log + ":\n" + tail(r.log, 12));
        stop(SIGTERM);
      }
    }
    for (std::size_t i = 0; i < programs_.size(); ++i) {
      const Child& p = programs_[i];
      if (!p.running && !rank_noted[i]) {
        rank_noted[i] = true;
        if (exit_code(p.status) != 0) {
          say(p.what + " ended: " + describe_status(p.status) +
              (programs_.size() > 1 ? "; stopping the other ranks" : ""));
          stop(SIGTERM);
        }
      }
    }
    if (kill_at && Clock::now() >= *kill_at) {
      say("the program did not stop within 5 s; killing it");
      signal_programs(SIGKILL);
      kill_at = Clock::now() + std::chrono::hours(1);
    }
    int sig = 0;
    if (wait_signal(100, &sig)) {
      if (!interrupted_) {
        interrupted_ = true;
        interrupt_signal_ = sig;
        say(std::string("got ") + strsignal(sig) + "; passing it to the program");
        stop(sig);
      } else {
        signal_programs(SIGKILL);
      }
    }
  }
  for (std::size_t i = 0; i < programs_.size(); ++i) {
    const Child& p = programs_[i];
    if (!rank_noted[i] && exit_code(p.status) != 0)
      say(p.what + " ended: " + describe_status(p.status));
  }
  // What the program left running in its group (background children) goes too.
  if (program_group_ > 0 && kill(-program_group_, SIGTERM) == 0) {
    auto until = Clock::now() + std::chrono::seconds(3);
    int sig = 0;
    while (kill(-program_group_, 0) == 0 && Clock::now() < until) wait_signal(100, &sig);
    kill(-program_group_, SIGKILL);
  }
  if (gave_terminal_) tcsetpgrp(0, getpgrp());
  int code = 0;
  for (const Child& p : programs_) {
    if (exit_code(p.status) != 0) {
      code = exit_code(p.status);
      break;
    }
  }
  return code;
}

void Launcher::stop_servers() {
  for (ServerRun& r : servers_) {
    if (r.stdin_pipe >= 0) {
      close(r.stdin_pipe);
      r.stdin_pipe = -1;
    }
    if (r.child.running) kill(-r.child.pid, SIGTERM);
  }
  auto until = Clock::now() + std::chrono::seconds(10);
  for (;;) {
    bool running = false;
    for (const ServerRun& r : servers_) running = running || r.child.running;
    if (!running) break;
    int sig = 0;
    bool again = wait_signal(100, &sig);
    if (again || Clock::now() >= until) {
      for (ServerRun& r : servers_) {
        if (!r.child.running) continue;
        if (!again) say(r.child.what + " did not stop within 10 s; killing it");
        kill(-r.child.pid, SIGKILL);
      }
      until = Clock::now() + std::chrono::hours(1);
    }
  }
  for (ServerRun& r : servers_) {
    if (r.stdout_pipe >= 0) close(r.stdout_pipe);
    r.stdout_pipe = -1;
  }
}

void Launcher::report_outputs() {
  if (o_.out.empty()) return;
  bool recording = false;
  for (const Server& s : c_.servers) {
    if (s.transport == Transport::kFile) {
      recording = true;
      say("recording of server '" + s.name + "': " + s.path + " (replay: crreplay " + s.path +
          ", or crserver --config " + o_.config + " --name " + s.name + ")");
    }
  }
  if (!c_.servers.empty() && !recording) {
    tessera::wall::Layout layout;
    tessera::png::Image wall;
    long frame = 0;
    std::string error;
    std::string file = o_.out + "/wall.png";
    if (tessera::wall::from_config(c_, "", "", &layout, &error) &&
        tessera::wall::assemble(layout, -1, &wall, &frame, &error) &&
        tessera::png::write(file, wall, tessera::png::Channels::kRgb, &error)) {
      say("wall image: " + file + " (frame " + std::to_string(frame) + ", " +
          std::to_string(wall.width) + "x" + std::to_string(wall.height) + ")");
    } else {
      say("no wall image: " + error);
    }
    std::set<std::string> dirs;
    for (const Server& s : c_.servers) {
      if (!s.frame_dir.empty()) dirs.insert(s.frame_dir);
    }
    for (const std::string& d : dirs) say("frames: " + d);
  }
  // Files the perf SPUs were told to write, wherever they are.
  std::vector<std::string> perf;
  for (int rank = 0; rank < c_.application.processes; ++rank) {
    for (const tessera::ChainEntry& e :
         tessera::config::chain_for_rank(c_.application.chain, rank, c_.application.processes)) {
      if (e.name == "perf" && e.settings.count("file")) perf.push_back(e.settings.at("file"));
    }
  }
  for (const Server& s : c_.servers) {
    for (const tessera::ChainEntry& e : s.chain) {
      if (e.name == "perf" && e.settings.count("file")) perf.push_back(e.settings.at("file"));
    }
  }
  std::vector<std::string> written;
  for (const std::string& f : perf) {
    std::error_code ec;
    bool there = fs::exists(f, ec);
    say("perf: " + f + (there ? "" : " (not written)"));
    if (there) written.push_back(f);
  }
  plot_perf(written);
  say("logs: " + log_dir_);
}

// crperf's summary and plots of this run's perf files, in OUT/plots.
void Launcher::plot_perf(const std::vector<std::string>& files) {
  std::string crperf = bin_ + "/crperf";
  std::error_code ec;
  if (files.empty() || o_.out.empty() || !fs::exists(crperf, ec)) return;
  std::string plots = o_.out + "/plots";
  std::vector<std::string> args = {crperf, "--out", plots};
  args.insert(args.end(), files.begin(), files.end());
  std::string log = log_dir_ + "/crperf.log";
  pid_t pid = fork();
  if (pid == 0) {
    int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    say("crperf failed (see " + log + ")");
    return;
  }
  say("perf summary: " + log + "; plots: " + plots);
}

int Launcher::run() {
  plan();
  if (o_.dry_run) return dry_run();
  std::error_code ec;
  if (!fs::exists(faker_, ec)) {
    say("the faker is not at " + faker_ + " (crlaunch finds it beside its own bin/)");
    return kExitTrouble;
  }
  if (!servers_.empty() && !fs::exists(crserver_, ec)) {
    say("crserver is not at " + crserver_);
    return kExitTrouble;
  }
  // A signal ignored when crlaunch starts (nohup, a shell's background job) stays ignored,
  // here and in what it starts; the others are taken with sigtimedwait.
  sigemptyset(&handled_);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (sigaction(s, nullptr, &old) == 0 && old.sa_handler != SIG_IGN) sigaddset(&handled_, s);
  }
  sigaddset(&handled_, SIGCHLD);
  sigset_t mask = handled_;
  sigaddset(&mask, SIGTTOU);
  sigprocmask(SIG_BLOCK, &mask, &old_mask_);
  signal(SIGPIPE, SIG_IGN);
  // Processes the program leaves behind become ours, so they can be reaped and stopped.
  prctl(PR_SET_CHILD_SUBREAPER, 1);

  std::string tmp = env_or("TMPDIR", "/tmp") + "/crlaunch-XXXXXX";
  std::vector<char> buf(tmp.begin(), tmp.end());
  buf.push_back(0);
  if (!mkdtemp(buf.data())) {
    say("cannot make a directory " + tmp + ": " + strerror(errno));
    return kExitTrouble;
  }
  run_dir_ = buf.data();
  log_dir_ = run_dir_;
  if (!o_.out.empty()) {
    log_dir_ = fs::absolute(o_.out).lexically_normal().string() + "/logs";
    fs::create_directories(log_dir_, ec);
    if (ec) {
      say("cannot make " + log_dir_ + ": " + ec.message());
      return kExitTrouble;
    }
  }

  int code = kExitTrouble;
  if (start_servers() && wait_ready() && start_programs()) {
    code = supervise();
    if (code == 0 && server_failed_) code = kExitTrouble;
  } else {
    signal_programs(SIGKILL);
    if (interrupted_) code = 128 + interrupt_signal_;
  }
  stop_servers();
  // Reap what is left (adopted processes that already ended).
  reap();
  report_outputs();
  if (o_.out.empty() && code != 0 && !servers_.empty()) {
    say("server logs kept in " + run_dir_);
  } else {
    fs::remove_all(run_dir_, ec);
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Options o = parse_args(argc, argv);
  tessera::config::LoadOptions options;
  options.spu_dir = o.spu_dir;
  options.out_dir = o.out;
  Config c;
  std::string error;
  if (!tessera::config::load(o.config, options, &c, &error)) {
    say(error);
    return kExitUsage;
  }
  return Launcher(std::move(o), std::move(c)).run();
}
