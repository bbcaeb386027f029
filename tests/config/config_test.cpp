// The configuration file: every example in conf/ loads, and every kind of mistake gives a
// message that names the file, the line, the key and the value, and says what is allowed.

#include <gtest/gtest.h>

#include "tessera/config/config.h"

#include <dirent.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace {

using tessera::config::Config;
using tessera::config::LoadOptions;

LoadOptions options() {
  LoadOptions o;
  o.spu_dir = TESSERA_SPU_DIR;
  return o;
}

bool has_module(const std::string& name) {
  return std::filesystem::exists(std::string(TESSERA_SPU_DIR) + "/lib" + name + "spu.so");
}

// Loads `text` as test.toml; the error message is returned, "" on success.
std::string error_of(const std::string& text, LoadOptions o = options()) {
  Config c;
  std::string error;
  if (tessera::config::parse(text, "test.toml", o, &c, &error)) return "";
  return error;
}

Config parsed(const std::string& text, LoadOptions o = options()) {
  Config c;
  std::string error;
  EXPECT_TRUE(tessera::config::parse(text, "test.toml", o, &c, &error)) << error;
  return c;
}

const char* kOneServer = R"(
[[server]]
name = "s0"
chain = [{ spu = "null" }]
)";

#define EXPECT_HAS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << "in: " << (haystack)

TEST(ConfigExamples, EveryExampleLoads) {
  std::vector<std::string> files;
  if (DIR* d = opendir(TESSERA_CONF_DIR)) {
    while (dirent* e = readdir(d)) {
      std::string f = e->d_name;
      if (f.size() > 5 && f.compare(f.size() - 5, 5, ".toml") == 0)
        files.push_back(std::string(TESSERA_CONF_DIR) + "/" + f);
    }
    closedir(d);
  }
  std::sort(files.begin(), files.end());
  // The examples the issue names, at least.
  for (const char* want : {"one-server", "wall-2x2", "wall-3x2", "wall-3x3", "wall-6x4"}) {
    std::string f = std::string(TESSERA_CONF_DIR) + "/" + want + ".toml";
    EXPECT_NE(std::find(files.begin(), files.end(), f), files.end()) << f << " is missing";
  }
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    Config c;
    std::string error;
    LoadOptions o = options();
    o.out_dir = testing::TempDir() + "/out";
    if (!tessera::config::load(f, o, &c, &error)) {
      // An SPU another part of the project is still writing may not be built yet: then the
      // message must say so, and the rest of the file must still be right.
      bool missing = false;
      for (const char* spu : {"tilesort", "perf"}) {
        if (!has_module(spu) &&
            error.find("unknown SPU '" + std::string(spu) + "'") != std::string::npos)
          missing = true;
      }
      ASSERT_TRUE(missing) << error;
      std::printf("note: %s needs an SPU this build lacks: %s\n", f.c_str(), error.c_str());
      o.check_spus = false;
      ASSERT_TRUE(tessera::config::load(f, o, &c, &error)) << error;
    }
    EXPECT_FALSE(c.servers.empty());
    EXPECT_FALSE(c.application.chain.empty());
    if (c.is_wall()) {
      EXPECT_EQ(c.application.chain.back().name, "tilesort");
      // One server per tile, in tile order: tile T is shown by server T.
      ASSERT_EQ(c.mural.tiles.size(), c.servers.size());
      long area = 0;
      for (std::size_t t = 0; t < c.mural.tiles.size(); ++t) {
        EXPECT_EQ(c.mural.tiles[t].server, static_cast<int>(t));
        area += long(c.mural.tiles[t].width) * c.mural.tiles[t].height;
      }
      // Tiles do not overlap (checked by the loader), so covering means equal areas.
      EXPECT_EQ(area, long(c.mural.width) * c.mural.height) << "the tiles leave gaps";
    } else {
      EXPECT_EQ(c.servers.size(), 1u);
      EXPECT_EQ(c.application.chain.back().name, "pack");
    }
  }
}

TEST(ConfigExamples, WallSizes) {
  struct Want {
    const char* file;
    int cols, rows;
  };
  for (Want w : {Want{"wall-2x2", 2, 2}, Want{"wall-3x2", 3, 2}, Want{"wall-3x3", 3, 3},
                 Want{"wall-6x4", 6, 4}}) {
    Config c;
    std::string error;
    LoadOptions o = options();
    o.check_spus = false;
    ASSERT_TRUE(tessera::config::load(std::string(TESSERA_CONF_DIR) + "/" + w.file + ".toml", o, &c,
                                      &error))
        << error;
    EXPECT_EQ(c.mural.tiles.size(), std::size_t(w.cols * w.rows)) << w.file;
    std::set<int> xs, ys;
    for (const auto& t : c.mural.tiles) {
      xs.insert(t.x);
      ys.insert(t.y);
      EXPECT_TRUE(c.servers[t.server].local);
      EXPECT_EQ(c.servers[t.server].port, 0) << "examples let the system pick ports";
    }
    EXPECT_EQ(xs.size(), std::size_t(w.cols)) << w.file;
    EXPECT_EQ(ys.size(), std::size_t(w.rows)) << w.file;
  }
}

TEST(ConfigErrors, SyntaxErrorNamesTheLine) {
  std::string e = error_of("[global]\nlog_level = \"warn\"\nspu_dir = /nope\n");
  EXPECT_HAS(e, "test.toml:3:");
  EXPECT_HAS(e, "TOML syntax error");
}

TEST(ConfigErrors, UnknownKeyListsTheKeys) {
  std::string e = error_of("[global]\nlog_level = \"warn\"\nlog_lvl = \"info\"\n");
  EXPECT_HAS(e, "test.toml:3: global.log_lvl = \"info\": unknown key");
  EXPECT_HAS(e, "secret_file, log_level, spu_dir");
  e = error_of(std::string(kOneServer) + "colour = 1\n");
  EXPECT_HAS(e, "test.toml:5: server[0].colour = 1: unknown key");
  EXPECT_HAS(e, "transport");
  e = error_of("[mirror]\nx = 1\n");
  EXPECT_HAS(e, "test.toml:1: mirror");
  EXPECT_HAS(e, "global, mural, server, application");
}

TEST(ConfigErrors, WrongType) {
  std::string e = error_of(std::string(kOneServer) + "port = \"7000\"\n");
  EXPECT_HAS(e, "test.toml:5: server[0].port = \"7000\": expected an integer, got a string");
  e = error_of(std::string(kOneServer) + "port = 70000\n");
  EXPECT_HAS(e, "server[0].port = 70000: out of range; allowed 0 to 65535");
  e = error_of(std::string(kOneServer) + "max_clients = 0\n");
  EXPECT_HAS(e, "server[0].max_clients = 0: out of range; allowed 1 to 4096");
  e = error_of(std::string(kOneServer) + "client_memory_mb = 0\n");
  EXPECT_HAS(e, "server[0].client_memory_mb = 0: out of range; allowed 1 to 16777216");
  e = error_of("[global]\nlog_level = 3\n");
  EXPECT_HAS(e, "test.toml:2: global.log_level = 3: expected a string");
  e = error_of("[global]\nlog_level = \"loud\"\n");
  EXPECT_HAS(e, "global.log_level = \"loud\": unknown level; allowed: error, warn, info, debug");
  e = error_of("[[server]]\nname = \"s0\"\ntransport = \"udp\"\n");
  EXPECT_HAS(e, "test.toml:3: server[0].transport = \"udp\"");
  EXPECT_HAS(e, "tcp, unix, file");
}

TEST(ConfigErrors, WrongOptionType) {
  // An SPU option's TOML type must be the option's: a bool is not "yes" in quotes.
  std::string e = error_of(std::string(kOneServer) +
                           "[application]\nchain = [{ spu = \"pack\", swap_sync = \"yes\" }]\n");
  EXPECT_HAS(e, "test.toml:6: application.chain[0].swap_sync = \"yes\"");
  EXPECT_HAS(e, "SPU 'pack' option 'swap_sync' is a bool");
  EXPECT_HAS(e, "not a string");
  e = error_of(std::string(kOneServer) +
               "[application]\nchain = [{ spu = \"pack\", compress = \"maybe\" }]\n");
  EXPECT_HAS(e, "application.chain[0].compress = \"maybe\"");
  EXPECT_HAS(e, "auto|on|off");
  e = error_of(std::string(kOneServer) +
               "[application]\nchain = [{ spu = \"print\", file = 3 }]\n");
  EXPECT_HAS(e, "application.chain[0].file = 3: SPU 'print' option 'file' is a string");
}

TEST(ConfigErrors, UnknownSpuListsTheSpus) {
  std::string e = error_of("[[server]]\nname = \"s0\"\nchain = [{ spu = \"rendr\" }]\n");
  EXPECT_HAS(e, "test.toml:3: server[0].chain[0].spu = \"rendr\": unknown SPU 'rendr'");
  for (const char* spu : {"null", "pack", "passthrough", "print", "render"}) EXPECT_HAS(e, spu);
}

TEST(ConfigErrors, UnknownOptionListsTheSpusOptions) {
  std::string e = error_of(std::string(kOneServer) +
                           "[application]\nchain = [\n  { spu = \"print\", fil = \"x\" },\n]\n");
  EXPECT_HAS(e, "test.toml:7: application.chain[0].fil = \"x\"");
  EXPECT_HAS(e, "SPU 'print' has no option 'fil' (its options: file, filter)");
  e = error_of("[[server]]\nname = \"s0\"\nchain = [{ spu = \"null\", frame_dir = \"/tmp\" }]\n");
  EXPECT_HAS(e, "SPU 'null' has no option 'frame_dir' (its options: none)");
}

TEST(ConfigErrors, TileOutsideTheMural) {
  std::string e = error_of(std::string(kOneServer) +
                           "[mural]\nwidth = 100\nheight = 100\ntiles = [\n"
                           "  { server = \"s0\", x = 50, y = 0, width = 60, height = 100 },\n]\n");
  EXPECT_HAS(e, "test.toml:9: mural.tiles[0]");
  EXPECT_HAS(e, "(50,0 to 110,100) reaches outside the 100x100 mural");
}

TEST(ConfigErrors, TileOfAnUnknownServer) {
  std::string e = error_of(std::string(kOneServer) +
                           "[mural]\ntiles = [\n"
                           "  { server = \"s1\", x = 0, y = 0, width = 60, height = 100 },\n]\n");
  EXPECT_HAS(e, "test.toml:7: mural.tiles[0].server = \"s1\"");
  EXPECT_HAS(e, "no [[server]] has this name (servers: s0)");
}

TEST(ConfigErrors, OverlappingTiles) {
  std::string e = error_of(std::string(kOneServer) +
                           "[mural]\ntiles = [\n"
                           "  { server = \"s0\", x = 0, y = 0, width = 60, height = 60 },\n"
                           "  { server = \"s0\", x = 59, y = 59, width = 10, height = 10 },\n]\n");
  EXPECT_HAS(e, "test.toml:8: mural.tiles[1]: the tile overlaps mural.tiles[0] (line 7)");
  // Touching edges are not an overlap (tilesort need not be built for that).
  LoadOptions layout_only = options();
  layout_only.check_spus = false;
  EXPECT_EQ(error_of(std::string(kOneServer) +
                         "[mural]\ntiles = [\n"
                         "  { server = \"s0\", x = 0, y = 0, width = 60, height = 60 },\n"
                         "  { server = \"s0\", x = 60, y = 0, width = 10, height = 60 },\n]\n",
                     layout_only),
            "");
}

TEST(ConfigErrors, ServerMistakes) {
  std::string e = error_of("[[server]]\nport = 0\n");
  EXPECT_HAS(e, "test.toml:1: server[0].name: is missing");
  e = error_of(std::string(kOneServer) + std::string(kOneServer));
  EXPECT_HAS(
      e,
      "test.toml:7: server[1].name = \"s0\": a server of this name is already defined on line 2");
  e = error_of(
      "[[server]]\nname = \"a\"\nport = 7100\n[[server]]\nname = \"b\"\nport = 7100\n"
      "[mural]\ntiles = [{ server = \"a\", x = 0, y = 0, width = 1, height = 1 },"
      "{ server = \"b\", x = 1, y = 0, width = 1, height = 1 }]\n");
  EXPECT_HAS(e, "test.toml:6: server[1].port = 7100: server 'a' (line 1) uses it too");
  e = error_of("[[server]]\nname = \"u\"\ntransport = \"unix\"\nchain = [{ spu = \"null\" }]\n");
  EXPECT_HAS(e, "server[0].path: is missing: transport \"unix\" needs the socket's path");
  e = error_of("[[server]]\nname = \"a\"\n[[server]]\nname = \"b\"\n");
  EXPECT_HAS(e, "2 servers but no mural.tiles");
  e = error_of("[[server]]\nname = \"a\"\nchain = [{ spu = \"null\" }, { spu = \"print\" }]\n");
  EXPECT_HAS(e, "server[0].chain[0].spu: SPU 'null' handles every call itself");
  e = error_of("[[server]]\nname = \"a\"\nchain = [{ spu = \"null\" }]\nframe_dir = \"/tmp/f\"\n");
  EXPECT_HAS(e, "test.toml:4: server[0].frame_dir = \"/tmp/f\": the server's chain has no render");
}

TEST(ConfigErrors, ApplicationMistakes) {
  std::string e = error_of(std::string(kOneServer) +
                           "[application]\nchain = [{ spu = \"pack\", server = \"tcp://x:1\" }]\n");
  EXPECT_HAS(e, "application.chain[0].server: set by crlaunch from [[server]]; leave it out");
  e = error_of(std::string(kOneServer) + "[application]\nchain = [{ spu = \"passthrough\" }]\n");
  EXPECT_HAS(e,
             "'passthrough' handles every call itself; the application chain of this file ends "
             "in pack");
  e = error_of(std::string(kOneServer) + "[application]\nprocesses = 0\n");
  EXPECT_HAS(e, "application.processes = 0: out of range; allowed 1 to 1024");
  e = error_of(std::string(kOneServer) +
               "[application]\nchain = [{ spu = \"print\", file = \"${NOPE}/x\" }]\n");
  EXPECT_HAS(e, "unknown variable ${NOPE}; here there are ${CONFIG_DIR}, ${OUT}, ${RANK}, ${SIZE}");
  e = error_of(std::string(kOneServer) +
               "[application]\nchain = [{ spu = \"print\", filter = \"glA*;glB*\" }]\n");
  EXPECT_HAS(e, "cannot contain ';'");
  e = error_of("[application]\nchain = [{ spu = \"print\" }]\n");
  EXPECT_HAS(e,
             "test.toml:2: application.chain[0].spu: the chain ends in 'print', which passes "
             "calls on");
  e = error_of("");
  EXPECT_HAS(e, "nothing to run");
}

TEST(ConfigErrors, MissingFile) {
  Config c;
  std::string error;
  EXPECT_FALSE(tessera::config::load("/nonexistent/x.toml", options(), &c, &error));
  EXPECT_HAS(error, "/nonexistent/x.toml: cannot read the configuration file (no such file)");
}

TEST(Config, OneServerDefaults) {
  Config c = parsed("[[server]]\nname = \"s0\"\n");
  ASSERT_EQ(c.servers.size(), 1u);
  const auto& s = c.servers[0];
  EXPECT_TRUE(s.local);
  EXPECT_EQ(s.listen_address(), "tcp://127.0.0.1:0");
  ASSERT_EQ(s.chain.size(), 1u);
  EXPECT_EQ(s.chain[0].name, "render");
  EXPECT_TRUE(s.frame_dir.empty()) << "no frames unless asked";
  EXPECT_EQ(s.max_clients, 256);
  EXPECT_EQ(parsed("[[server]]\nname = \"s0\"\nmax_clients = 8\n").servers[0].max_clients, 8);
  EXPECT_EQ(s.client_memory_mb, 4096);
  EXPECT_EQ(
      parsed("[[server]]\nname = \"s0\"\nclient_memory_mb = 64\n").servers[0].client_memory_mb, 64);
  ASSERT_EQ(c.application.chain.size(), 1u);
  EXPECT_EQ(c.application.chain[0].name, "pack");
  EXPECT_EQ(c.application.processes, 1);
  auto opts = tessera::config::terminal_options(c, {"tcp://127.0.0.1:4000"});
  ASSERT_EQ(opts.size(), 1u);
  EXPECT_EQ(opts[0], (std::pair<std::string, std::string>("server", "tcp://127.0.0.1:4000")));
}

TEST(Config, OutDirAndVariables) {
  LoadOptions o = options();
  o.out_dir = "/tmp/run1";
  Config c = parsed(
      "[global]\nsecret_file = \"${CONFIG_DIR}/secret\"\n"
      "[[server]]\nname = \"s0\"\nchain = [{ spu = \"print\", file = \"${OUT}/${SERVER}.log\" },"
      " { spu = \"render\" }]\n"
      "[application]\nprocesses = 3\nchain = [{ spu = \"print\", file = \"${OUT}/app-${RANK}-of-"
      "${SIZE}.log\" }]\n",
      o);
  const auto& s = c.servers[0];
  EXPECT_EQ(s.chain[0].settings.at("file"), "/tmp/run1/s0.log");
  EXPECT_EQ(s.chain[1].settings.at("frame_dir"), "/tmp/run1/frames");
  EXPECT_EQ(s.frame_dir, "/tmp/run1/frames");
  EXPECT_EQ(c.global.secret_file, std::filesystem::current_path().string() + "/secret");
  auto rank2 = tessera::config::chain_for_rank(c.application.chain, 2, 3);
  EXPECT_EQ(rank2[0].settings.at("file"), "/tmp/run1/app-2-of-3.log");
  auto opts = tessera::config::terminal_options(c, {"tcp://h:1"});
  EXPECT_NE(std::find(opts.begin(), opts.end(),
                      std::pair<std::string, std::string>(
                          "secret_file", std::filesystem::current_path().string() + "/secret")),
            opts.end());
}

TEST(Config, FrameOptionsGoToRender) {
  Config c = parsed(
      "[[server]]\nname = \"s0\"\nframe_dir = \"/tmp/f\"\nframe_every = 5\nframe_prefix = \"x\"\n");
  const auto& r = c.servers[0].chain[0].settings;
  EXPECT_EQ(r.at("frame_dir"), "/tmp/f");
  EXPECT_EQ(r.at("frame_every"), "5");
  EXPECT_EQ(r.at("frame_prefix"), "x");
  EXPECT_EQ(c.servers[0].frame_prefix, "x");
  std::string e = error_of(
      "[[server]]\nname = \"s0\"\nframe_dir = \"/a\"\nchain = [{ spu = \"render\", frame_dir = "
      "\"/b\" }]\n");
  EXPECT_HAS(e, "also set as render.frame_dir in the server's chain; say it in one place");
}

TEST(Config, WallTerminalOptions) {
  LoadOptions o = options();
  o.check_spus = false;  // tilesort's module need not exist to describe a wall
  Config c = parsed(
      "server = [{ name = \"a\" }, { name = \"b\", transport = \"unix\", path = \"/tmp/b.sock\" "
      "}]\n"
      "[mural]\ntiles = [\n"
      "  { server = \"a\", x = 0, y = 0, width = 100, height = 50 },\n"
      "  { server = \"b\", x = 100, y = 0, width = 100, height = 50 },\n]\n",
      o);
  EXPECT_EQ(c.mural.width, 200);
  EXPECT_EQ(c.mural.height, 50);
  EXPECT_EQ(tessera::config::tiles_spec(c.mural), "0:0,0,100,50;1:100,0,100,50");
  EXPECT_EQ(c.servers[1].client_address(), "unix:///tmp/b.sock");
  auto opts = tessera::config::terminal_options(c, {"tcp://127.0.0.1:5", "unix:///tmp/b.sock"});
  std::map<std::string, std::string> m(opts.begin(), opts.end());
  EXPECT_EQ(m.at("servers"), "tcp://127.0.0.1:5,unix:///tmp/b.sock");
  EXPECT_EQ(m.at("tiles"), "0:0,0,100,50/1:100,0,100,50");
  EXPECT_EQ(m.at("mural"), "200x50");
  EXPECT_EQ(c.application.chain.back().name, "tilesort");
  // A server no tile uses is a mistake.
  std::string e = error_of(
      "server = [{ name = \"a\" }, { name = \"b\" }]\n"
      "[mural]\ntiles = [{ server = \"a\", x = 0, y = 0, width = 100, height = 50 }]\n",
      o);
  EXPECT_HAS(e, "server 'b' shows no tile");
}

TEST(Config, RemoteHost) {
  Config c = parsed("[[server]]\nname = \"far\"\nhost = \"node17.example\"\nport = 7000\n");
  const auto& s = c.servers[0];
  EXPECT_FALSE(s.local);
  EXPECT_EQ(s.listen_address(), "tcp://node17.example:7000");
  EXPECT_EQ(s.client_address(), "tcp://node17.example:7000");
  std::string e = error_of(
      "[[server]]\nname = \"far\"\nhost = \"node17.example\"\ntransport = \"unix\"\npath = "
      "\"/tmp/s\"\n");
  EXPECT_HAS(e, "a unix socket only reaches programs on its own machine");
}

}  // namespace
