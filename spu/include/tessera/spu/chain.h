#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tessera/spu/spu.h"

namespace tessera {

// One SPU of a chain as the configuration names it.
struct ChainEntry {
  std::string name;
  std::map<std::string, std::string> settings;  // option name -> text
};

// Reads a chain from the environment's form: chain "print,passthrough"; options
// "print.file=/tmp/log;1.filter=glX*" where the part before the dot is an SPU name (every
// instance of it) or a 0-based position in the chain (that instance only).
bool parse_chain_spec(const std::string& chain, const std::string& options,
                      std::vector<ChainEntry>* out, std::string* error);

// CR_SPU_DIR, else the spu/ folder beside the library or program this code is linked into
// (build/lib/spu for the faker in build/lib, and for programs in build/bin).
std::string default_spu_dir();
// SPU names found in `dir`, sorted.
std::vector<std::string> available_spus(const std::string& dir);

// A loaded descriptor and the library that holds it (kept open for the process lifetime:
// SPU code may still run in other threads during exit).
struct SpuModule {
  const SpuDescriptor* descriptor = nullptr;
  std::string path;
};
bool load_spu_module(const std::string& dir, const std::string& name, SpuModule* out,
                     std::string* error);

class Chain {
 public:
  // Loads and creates the SPUs back to front. The last must be terminal. Calls that still
  // fall off the end are refused with a message naming the command.
  static std::unique_ptr<Chain> load(const std::vector<ChainEntry>& entries,
                                     const std::string& spu_dir, SpuHost& host, std::string* error);
  ~Chain();
  Chain(const Chain&) = delete;
  Chain& operator=(const Chain&) = delete;

  const DispatchTable& head() const { return spus_.front()->table; }
  // The head's table for the calling thread (Spu::thread_table).
  const DispatchTable& head_for_thread() const { return *spus_.front()->thread_table(); }
  std::size_t size() const { return spus_.size(); }
  Spu& spu(std::size_t i) { return *spus_[i]; }
  const std::vector<std::string>& names() const { return names_; }
  void shutdown();

 private:
  Chain();
  Refuser end_;
  DispatchTable end_table_{};
  std::vector<std::unique_ptr<Spu>> spus_;  // head first
  std::vector<std::string> names_;
  bool shut_down_ = false;
};

}  // namespace tessera
