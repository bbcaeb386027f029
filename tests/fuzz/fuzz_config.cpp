// The configuration loader (config/): any text is a configuration that loads or an error
// that names the file, line and key. SPU names and options are not checked (that needs the
// modules); the layout, servers, tiles and chains are.

#include <cstddef>
#include <cstdint>
#include <string>

#include "tessera/config/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tessera;
  std::string text(reinterpret_cast<const char*>(data), size);
  config::LoadOptions options;
  options.check_spus = false;
  options.out_dir = "/nonexistent-fuzz-out";
  config::Config c;
  std::string error;
  if (config::parse(text, "/fuzz/wall.toml", options, &c, &error)) {
    // What crlaunch does next with a configuration that loaded.
    std::vector<std::string> addrs(c.servers.size(), "tcp://127.0.0.1:1");
    (void)config::terminal_options(c, addrs);
    (void)config::tiles_spec(c.mural);
    for (int rank = 0; rank < c.application.processes && rank < 64; ++rank)
      (void)config::chain_for_rank(c.application.chain, rank, c.application.processes);
  }
  return 0;
}
