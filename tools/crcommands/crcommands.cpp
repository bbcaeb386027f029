// crcommands: what the application side does with every GL command, read off a real pack SPU
// (the one-server stream, to `null:`): "travels" (encoded onto the stream, perhaps in
// another form, with its replies) or "refused" (the program's GL error and one message). One
// line per command, "name<TAB>status"; dispatch/gen/command_table.py turns it into
// docs/commands.md, where the commands answered on the client are named by the API
// description.

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tessera/dispatch/tables.h"
#include "tessera/spu/chain.h"

namespace {

class Host : public tessera::SpuHost {
 public:
  void enter() override {}
  void leave() override {}
  std::string process_name() const override { return "crcommands"; }
  bool probe() const override { return true; }
};

}  // namespace

int main(int argc, char** argv) {
  std::string dir = tessera::default_spu_dir();
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--spu-dir") == 0 && i + 1 < argc) {
      dir = argv[++i];
    } else {
      std::fprintf(stderr, "usage: crcommands [--spu-dir DIR]\n");
      return 2;
    }
  }
  Host host;
  std::vector<tessera::ChainEntry> entries;
  std::string error;
  std::unique_ptr<tessera::Chain> chain;
  if (tessera::parse_chain_spec("pack", "pack.server=null:", &entries, &error))
    chain = tessera::Chain::load(entries, dir, host, &error);
  if (!chain) {
    std::fprintf(stderr, "crcommands: cannot load the pack SPU from %s: %s\n", dir.c_str(),
                 error.c_str());
    return 1;
  }
  const tessera::Spu& pack = chain->spu(0);
  for (std::size_t i = 0; i < tessera::kCommandCount; ++i) {
    const tessera::CommandInfo& c = tessera::kCommands[i];
    if (c.flags & (tessera::CommandInfo::kGlx | tessera::CommandInfo::kWindowSystem)) continue;
    std::printf("%s\t%s\n", c.name, pack.refuses(i) ? "refused" : "travels");
  }
  chain->shutdown();
  return 0;
}
