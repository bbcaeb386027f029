#include "tessera/spu/chain.h"

#include <dirent.h>
#include <dlfcn.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <cstring>

#include "tessera/log.h"
#include "tessera/text.h"

namespace tessera {

bool parse_chain_spec(const std::string& chain, const std::string& options,
                      std::vector<ChainEntry>* out, std::string* error) {
  out->clear();
  for (const std::string& name : split(chain, ',')) out->push_back({name, {}});
  if (out->empty()) {
    *error = "the SPU chain is empty (set CR_SPU_CHAIN, e.g. CR_SPU_CHAIN=print,passthrough)";
    return false;
  }
  for (const std::string& item : split(options, ';')) {
    size_t dot = item.find('.');
    size_t eq = item.find('=');
    if (dot == std::string::npos || eq == std::string::npos || dot > eq || dot == 0 ||
        eq == dot + 1) {
      *error = "CR_SPU_OPTIONS item '" + item + "' is not of the form spu.option=value";
      return false;
    }
    std::string who = item.substr(0, dot);
    std::string opt = trim(item.substr(dot + 1, eq - dot - 1));
    std::string value = trim(item.substr(eq + 1));
    bool matched = false;
    char* end = nullptr;
    long pos = std::strtol(who.c_str(), &end, 10);
    if (!*end) {
      if (pos < 0 || pos >= static_cast<long>(out->size())) {
        *error = "CR_SPU_OPTIONS item '" + item + "' names position " + who +
                 " but the chain has " + std::to_string(out->size()) + " SPUs";
        return false;
      }
      (*out)[pos].settings[opt] = value;
      matched = true;
    } else {
      for (ChainEntry& e : *out) {
        if (e.name == who) {
          e.settings[opt] = value;
          matched = true;
        }
      }
    }
    if (!matched) {
      *error = "CR_SPU_OPTIONS item '" + item + "' names SPU '" + who +
               "', which is not in the chain (" + chain + ")";
      return false;
    }
  }
  return true;
}

std::string default_spu_dir() {
  const char* env = std::getenv("CR_SPU_DIR");
  if (env && *env) return env;
  Dl_info info;
  if (!dladdr(reinterpret_cast<void*>(&default_spu_dir), &info) || !info.dli_fname) return "spu";
  char real[PATH_MAX];
  std::string self = realpath(info.dli_fname, real) ? real : info.dli_fname;
  if (self.empty() || self.find('/') == std::string::npos) {
    // The main program: dli_fname may be empty; ask the kernel where it is.
    ssize_t n = readlink("/proc/self/exe", real, sizeof(real) - 1);
    if (n <= 0) return "spu";
    real[n] = 0;
    self = real;
  }
  std::string dir = self.substr(0, self.rfind('/'));
  if (dir.size() >= 4 && dir.compare(dir.size() - 4, 4, "/bin") == 0) {
    return dir.substr(0, dir.size() - 4) + "/lib/spu";
  }
  return dir + "/spu";
}

std::vector<std::string> available_spus(const std::string& dir) {
  std::vector<std::string> names;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      std::string f = e->d_name;
      if (f.size() > 9 && f.compare(0, 3, "lib") == 0 && f.compare(f.size() - 6, 6, "spu.so") == 0)
        names.push_back(f.substr(3, f.size() - 9));
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  return names;
}

bool load_spu_module(const std::string& dir, const std::string& name, SpuModule* out,
                     std::string* error) {
  bool plain = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
  std::string path = dir + "/lib" + name + "spu.so";
  void* h = plain ? dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL) : nullptr;
  if (!h) {
    std::vector<std::string> there = available_spus(dir);
    *error = "unknown SPU '" + name + "': no " + path + " (SPUs in " + dir + ": " +
             (there.empty() ? std::string("none") : join(there, ", ")) + ")";
    if (plain) {
      if (const char* e = dlerror(); e && std::strstr(e, "No such file") == nullptr)
        *error += "; dlopen said: " + std::string(e);
    }
    return false;
  }
  using DescriptorFn = const SpuDescriptor* (*)();
  auto fn = reinterpret_cast<DescriptorFn>(dlsym(h, "tessera_spu_descriptor"));
  const SpuDescriptor* d = fn ? fn() : nullptr;
  if (!d) {
    *error = path + " is not a Tessera SPU (no tessera_spu_descriptor)";
    return false;
  }
  if (d->abi != kSpuAbi || d->dispatch_abi != kDispatchAbi) {
    *error = path + " was built against another SPU interface or dispatch table; rebuild it";
    return false;
  }
  out->descriptor = d;
  out->path = path;
  return true;
}

Chain::Chain() : end_("reached the end of the SPU chain: no SPU in it handles this command") {
  end_.fill(end_table_);
}

std::unique_ptr<Chain> Chain::load(const std::vector<ChainEntry>& entries,
                                   const std::string& spu_dir, SpuHost& host, std::string* error) {
  if (entries.empty()) {
    *error = "the SPU chain is empty";
    return nullptr;
  }
  std::unique_ptr<Chain> chain(new Chain());
  std::vector<SpuModule> modules(entries.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    if (!load_spu_module(spu_dir, entries[i].name, &modules[i], error)) return nullptr;
  }
  for (size_t k = 0; k + 1 < entries.size(); ++k) {
    if (modules[k].descriptor->terminal) {
      *error = "SPU '" + entries[k].name +
               "' handles every call itself and must be last in the chain, but '" +
               entries[k + 1].name + "' follows it";
      return nullptr;
    }
  }
  if (!modules.back().descriptor->terminal) {
    *error = "the SPU chain ends in '" + entries.back().name +
             "', which passes calls on; end it with an SPU that handles them (passthrough, "
             "null, ...)";
    return nullptr;
  }
  const DispatchTable* next = &chain->end_table_;
  std::vector<std::unique_ptr<Spu>> built(entries.size());
  std::vector<const Spu*> downstream;  // built[k + 1 ...], nearest first
  for (size_t k = entries.size(); k-- > 0;) {
    const SpuDescriptor* d = modules[k].descriptor;
    OptionValues values;
    if (!values.parse(entries[k].name, d->options, d->option_count, entries[k].settings, error))
      return nullptr;
    if (k + 1 < entries.size()) downstream.insert(downstream.begin(), built[k + 1].get());
    SpuArgs args{*next, values, host, static_cast<int>(k), downstream};
    std::string why;
    built[k] = d->create(args, &why);
    if (!built[k]) {
      *error = "SPU '" + entries[k].name + "' could not start: " + why;
      return nullptr;
    }
    next = &built[k]->table;
  }
  chain->spus_ = std::move(built);
  for (const ChainEntry& e : entries) chain->names_.push_back(e.name);
  return chain;
}

void Chain::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  for (auto& s : spus_) s->shutdown();
}

Chain::~Chain() {
  shutdown();
}

}  // namespace tessera
