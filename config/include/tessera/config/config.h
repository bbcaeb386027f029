#pragma once

// The configuration file (TOML; reference in docs/config.md): the mural and its tiles, the
// servers and their SPU chains, the application side, and global settings. crlaunch runs a
// whole configuration, `crserver --config FILE --name NAME` one server of it, and crwall
// assembles a frame of its tiles. Loading validates everything, SPU names and options
// against the modules in the SPU directory included, so a configuration that loads runs.

#include <string>
#include <vector>

#include "tessera/spu/chain.h"

namespace tessera::config {

struct Global {
  std::string secret_file;  // empty: no shared secret
  std::string log_level;    // empty: the processes' own default (CR_LOG_LEVEL, else warn)
  std::string spu_dir;      // the directory the SPUs were checked against (always set)
  // Servers may listen beyond loopback without a secret (crserver --insecure): a trusted
  // network's choice, never the default.
  bool insecure = false;
};

enum class Transport { kTcp, kUnix, kFile };
const char* transport_name(Transport t);

struct Server {
  std::string name;
  std::string host;   // where it runs
  bool local = true;  // host is this machine: started directly, not over ssh
  Transport transport = Transport::kTcp;
  int port = 0;         // tcp; 0 lets the system choose (crlaunch reads it from a port file)
  std::string listen;   // tcp: the host part crserver listens on
  std::string path;     // unix: the socket; file: the recording
  std::string display;  // DISPLAY for the server process; empty: inherited
  std::vector<ChainEntry> chain;  // head first, terminal last; frame options already applied
  std::string frame_dir;          // where its render SPU writes frames (empty: none)
  std::string frame_prefix = "frame";
  int deadlock_timeout = 30;    // seconds a parked stream waits before it is reported; 0 never
  int max_clients = 256;        // clients served at once; more are refused until one leaves
  int client_memory_mb = 4096;  // MiB one client's textures, buffers and renderbuffers may take
  int line = 0;                 // of its table in the file, for messages

  // The address crserver listens on ("tcp://HOST:PORT", "unix:///PATH").
  std::string listen_address() const;
  // The address clients use; for tcp port 0 only known once the server runs.
  std::string client_address() const;
};

struct Tile {
  int server = 0;                           // index into Config::servers
  int x = 0, y = 0, width = 0, height = 0;  // mural pixels, origin top-left, y down
};

struct Mural {
  int width = 0, height = 0;  // 0 when there are no tiles
  std::vector<Tile> tiles;
};

struct Application {
  // Head first. With servers the last entry is the terminal the configuration implies
  // (pack for one server without tiles, tilesort for a wall) holding the user's options for
  // it; the server addresses and tiles are added by terminal_options() at launch.
  std::vector<ChainEntry> chain;
  int processes = 1;  // copies of the program (parallel programs), ranks 0..N-1
};

struct Config {
  std::string path;        // the file, as given
  std::string config_dir;  // its directory, absolute
  Global global;
  Mural mural;
  std::vector<Server> servers;
  Application application;

  bool is_wall() const { return !mural.tiles.empty(); }
  // The index of the server called `name`, or -1.
  int find_server(const std::string& name) const;
};

struct LoadOptions {
  // SPU directory to check against and to run from; empty: the config's global.spu_dir,
  // else CR_SPU_DIR, else default_spu_dir().
  std::string spu_dir;
  // crlaunch --out: the value of ${OUT}, and servers' frame_dir defaults to OUT/frames.
  // Empty: ${OUT} is "." and no frames are written unless the file says where.
  std::string out_dir;
  // Checking SPU names and options needs their modules; tools that only want the layout of
  // the wall (crwall) may skip it.
  bool check_spus = true;
};

// Reads and validates `path`. On error returns false with one message of the form
// "FILE:LINE: KEY = VALUE: what is wrong; what is allowed".
bool load(const std::string& path, const LoadOptions& options, Config* out, std::string* error);
// The same from text (tests); `path` is only used in messages and for ${CONFIG_DIR}.
bool parse(const std::string& text, const std::string& path, const LoadOptions& options,
           Config* out, std::string* error);

// The options crlaunch gives the application chain's terminal: the server addresses
// (`addresses[i]` for servers[i], as known once they run), the tiles and mural for a wall,
// the secret file. Returns them as option-value pairs for the last chain entry; tiles are
// separated by '/' (tilesort takes '/', ';' or blanks) so CR_SPU_OPTIONS can carry them.
std::vector<std::pair<std::string, std::string>> terminal_options(
    const Config& config, const std::vector<std::string>& addresses);

// tilesort's tile list, "S:X,Y,W,H;..." in tile order.
std::string tiles_spec(const Mural& mural);

// Replaces ${RANK} and ${SIZE} in the application chain's option values for one process.
std::vector<ChainEntry> chain_for_rank(const std::vector<ChainEntry>& chain, int rank, int size);

}  // namespace tessera::config
