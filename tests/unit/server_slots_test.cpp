// CR_SERVER_SLOTS: slot files taken by exclusive flock, first free first, waited for when all
// are held; and the faker adding a slot's options to CR_SPU_OPTIONS in a process of its own.

#include <gtest/gtest.h>

#include <dlfcn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <thread>

#include "tessera/dispatch_table.h"
#include "tessera/spu/server_slots.h"

namespace {

namespace fs = std::filesystem;
using tessera::ServerSlot;

// A fresh directory per test, with the given slot files.
std::string make_dir(const std::string& name,
                     const std::vector<std::pair<std::string, std::string>>& files) {
  std::string dir = testing::TempDir() + "/server_slots_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& [file, text] : files) std::ofstream(dir + "/" + file) << text;
  return dir;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(ServerSlots, FirstFreeSlotInNumericOrder) {
  std::string dir = make_dir("order", {{"slot-10", "pack.server=tcp://127.0.0.1:10"},
                                       {"slot-2", "pack.server=tcp://127.0.0.1:2"},
                                       {"README", "not a slot"}});
  std::string error;
  ServerSlot a, b, c;
  ASSERT_TRUE(tessera::take_server_slot(dir, &a, &error)) << error;
  EXPECT_EQ(a.path, dir + "/slot-2");
  EXPECT_EQ(a.options, "pack.server=tcp://127.0.0.1:2");
  // A second open of a held file is refused the lock, in this process as in any other.
  ASSERT_TRUE(tessera::take_server_slot(dir, &b, &error)) << error;
  EXPECT_EQ(b.path, dir + "/slot-10");
  tessera::release_server_slot(&a);
  EXPECT_EQ(a.fd, -1);
  ASSERT_TRUE(tessera::take_server_slot(dir, &c, &error)) << error;
  EXPECT_EQ(c.path, dir + "/slot-2");
  tessera::release_server_slot(&b);
  tessera::release_server_slot(&c);
}

TEST(ServerSlots, ItemsOnLinesAndSemicolonsBecomeOneOptionString) {
  std::string dir = make_dir(
      "items",
      {{"slot-0", "tilesort.servers=tcp://a:1,tcp://b:2\n\n  tilesort.tiles=grid:2x2 ;x.y=1\n"}});
  std::string error;
  ServerSlot s;
  ASSERT_TRUE(tessera::take_server_slot(dir, &s, &error)) << error;
  EXPECT_EQ(s.options, "tilesort.servers=tcp://a:1,tcp://b:2;tilesort.tiles=grid:2x2;x.y=1");
  tessera::release_server_slot(&s);
  EXPECT_EQ(tessera::append_options("", "a.b=1"), "a.b=1");
  EXPECT_EQ(tessera::append_options("a.b=1", ""), "a.b=1");
  EXPECT_EQ(tessera::append_options("a.b=1", "c.d=2"), "a.b=1;c.d=2");
}

TEST(ServerSlots, WaitsWhileAllAreHeld) {
  std::string dir = make_dir("wait", {{"slot-0", "a.b=0"}, {"slot-1", "a.b=1"}});
  std::string error;
  ServerSlot a, b;
  ASSERT_TRUE(tessera::take_server_slot(dir, &a, &error)) << error;
  ASSERT_TRUE(tessera::take_server_slot(dir, &b, &error)) << error;
  std::promise<void> waiting;
  ServerSlot got;
  bool ok = false;
  std::thread t([&] {
    std::string e;
    ok = tessera::take_server_slot(dir, &got, &e, [&] { waiting.set_value(); });
  });
  waiting.get_future().wait();  // it found none free
  tessera::release_server_slot(&b);
  t.join();
  ASSERT_TRUE(ok);
  EXPECT_EQ(got.path, dir + "/slot-1");
  EXPECT_EQ(got.options, "a.b=1");
  tessera::release_server_slot(&a);
  tessera::release_server_slot(&got);
}

TEST(ServerSlots, MissingOrEmptyDirectoryIsAnError) {
  std::string error;
  ServerSlot s;
  EXPECT_FALSE(tessera::take_server_slot(testing::TempDir() + "/no_such_slots_dir", &s, &error));
  EXPECT_NE(error.find("no_such_slots_dir"), std::string::npos) << error;
  std::string dir = make_dir("empty", {{"other", "x.y=1"}});
  EXPECT_FALSE(tessera::take_server_slot(dir, &s, &error));
  EXPECT_NE(error.find("holds no slot-* file"), std::string::npos) << error;
}

// Runs FakerAddsTheFreeSlotsOptions's child half in a process of its own (this binary again):
// the faker with CR_SERVER_SLOTS=dir makes one GLX call. Returns its exit status.
int run_faker_child(const std::string& dir, const char* chain, const char* options,
                    const std::string& stderr_path) {
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    setenv("TESSERA_SLOTS_CHILD", "1", 1);
    setenv("CR_SPU_CHAIN", chain, 1);
    setenv("CR_SPU_OPTIONS", options, 1);
    setenv("CR_SPU_DIR", TESSERA_SPU_DIR, 1);
    setenv("CR_SERVER_SLOTS", dir.c_str(), 1);
    if (!freopen(stderr_path.c_str(), "w", stderr)) _exit(5);
    execl("/proc/self/exe", "unit_tests", "--gtest_filter=ServerSlots.FakerAddsTheFreeSlotsOptions",
          static_cast<char*>(nullptr));
    _exit(2);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

// The faker in a process of its own (re-running this binary): its chain's options get the
// items of the slot it takes. This process holds slot-0, so the child must take slot-1.
TEST(ServerSlots, FakerAddsTheFreeSlotsOptions) {
  if (getenv("TESSERA_SLOTS_CHILD")) {
    // The child: load the faker and make one GLX call, which builds the chain.
    void* h = dlopen(TESSERA_FAKER_PATH, RTLD_NOW | RTLD_LOCAL);
    if (!h) _exit(3);
    auto create = reinterpret_cast<GLXContext (*)(Display*, XVisualInfo*, GLXContext, Bool)>(
        dlsym(h, "glXCreateContext"));
    exit(create && create(nullptr, nullptr, nullptr, True) ? 0 : 4);
  }
  std::string dir = make_dir("faker", {});
  std::ofstream(dir + "/slot-0") << "print.file=" << dir << "/slot0.log\n";
  std::ofstream(dir + "/slot-1") << "print.file=" << dir << "/slot1.log\n";
  std::string error;
  ServerSlot held;
  ASSERT_TRUE(tessera::take_server_slot(dir, &held, &error)) << error;
  ASSERT_EQ(held.path, dir + "/slot-0");
  EXPECT_EQ(run_faker_child(dir, "print,null", "print.filter=glX*", "/dev/null"), 0);
  EXPECT_FALSE(fs::exists(dir + "/slot0.log"));
  EXPECT_NE(slurp(dir + "/slot1.log").find("glXCreateContext"), std::string::npos);
  tessera::release_server_slot(&held);
}

// A slot's items go through the same checks as CR_SPU_OPTIONS: one naming an SPU the chain
// lacks ends the program with the chain's message.
TEST(ServerSlots, FakerChecksTheSlotsOptions) {
  if (getenv("TESSERA_SLOTS_CHILD")) GTEST_SKIP();  // run by FakerAddsTheFreeSlotsOptions
  std::string dir = make_dir("faker_bad", {{"slot-0", "nosuch.option=1"}});
  std::string log = dir + "/stderr.log";
  EXPECT_EQ(run_faker_child(dir, "null", "", log), 1);
  EXPECT_NE(slurp(log).find("CR_SPU_OPTIONS item 'nosuch.option=1' names SPU 'nosuch'"),
            std::string::npos)
      << slurp(log);
}

}  // namespace
