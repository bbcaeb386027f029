#include "tessera/config/config.h"

#include <unistd.h>

#include <toml++/toml.h>
#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tessera/text.h"

namespace tessera::config {

const char* transport_name(Transport t) {
  switch (t) {
    case Transport::kTcp:
      return "tcp";
    case Transport::kUnix:
      return "unix";
    case Transport::kFile:
      return "file";
  }
  return "?";
}

namespace {

std::string bracket_host(const std::string& host) {
  return host.find(':') != std::string::npos ? "[" + host + "]" : host;
}

}  // namespace

std::string Server::listen_address() const {
  switch (transport) {
    case Transport::kTcp:
      return "tcp://" + bracket_host(listen) + ":" + std::to_string(port);
    case Transport::kUnix:
      return "unix://" + path;
    case Transport::kFile:
      return "file://" + path;
  }
  return {};
}

std::string Server::client_address() const {
  switch (transport) {
    case Transport::kTcp:
      return "tcp://" + bracket_host(local ? std::string("127.0.0.1") : host) + ":" +
             std::to_string(port);
    case Transport::kUnix:
      return "unix://" + path;
    case Transport::kFile:
      return "file://" + path;
  }
  return {};
}

int Config::find_server(const std::string& name) const {
  for (std::size_t i = 0; i < servers.size(); ++i) {
    if (servers[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

constexpr const char* kPackSpu = "pack";
constexpr const char* kTilesortSpu = "tilesort";

// Options of the application's terminal that crlaunch fills in from the configuration.
const std::map<std::string, std::string>& launcher_owned() {
  static const std::map<std::string, std::string> owned = {
      {"pack.server", "[[server]]"},
      {"pack.secret_file", "global.secret_file"},
      {"tilesort.servers", "[[server]]"},
      {"tilesort.tiles", "mural.tiles"},
      {"tilesort.mural", "mural.width/height"},
      {"tilesort.secret_file", "global.secret_file"},
  };
  return owned;
}

bool is_local_host(const std::string& host) {
  if (host.empty() || host == "localhost" || host == "127.0.0.1" || host == "::1") return true;
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return false;
  std::string self = name;
  return host == self || host == self.substr(0, self.find('.'));
}

std::string absolute_path(const std::string& p) {
  if (p.empty()) return p;
  std::error_code ec;
  std::filesystem::path a = std::filesystem::absolute(p, ec);
  return ec ? p : a.lexically_normal().string();
}

// A value as the file spells it, for messages.
std::string show(const toml::node& n) {
  std::ostringstream s;
  if (const auto* str = n.as_string()) {
    s << '"' << str->get() << '"';
  } else if (n.is_table()) {
    s << "{...}";
  } else if (n.is_array()) {
    s << "[...]";
  } else {
    n.visit([&s](const auto& v) { s << v; });
  }
  std::string out = s.str();
  if (out.size() > 70) out = out.substr(0, 67) + "...";
  return out;
}

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date or time";
  }
}

class Loader {
 public:
  Loader(std::string file, const LoadOptions& options, std::string* error)
      : file_(std::move(file)), options_(options), error_(error) {}

  bool run(const std::string& text, Config* out);

 private:
  // "FILE:LINE: KEY = VALUE: MESSAGE" (without " = VALUE" when there is none).
  bool fail(const toml::node* at, const std::string& key, const std::string& message,
            int line = 0) {
    if (at) line = static_cast<int>(at->source().begin.line);
    std::string where = file_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": ";
    std::string value = at && !key.empty() ? " = " + show(*at) : std::string();
    *error_ = where + key + value + (key.empty() ? "" : ": ") + message;
    return false;
  }
  int line_of(const toml::node& n) const { return static_cast<int>(n.source().begin.line); }

  bool check_keys(const toml::table& t, const std::string& where,
                  const std::vector<std::string>& allowed);
  bool get_string(const toml::table& t, const std::string& where, const char* key, std::string* out,
                  const std::map<std::string, std::string>& vars);
  bool get_int(const toml::table& t, const std::string& where, const char* key, long long lo,
               long long hi, int* out);
  bool get_table(const toml::table& t, const char* key, const toml::table** out);
  bool expand(const toml::node& at, const std::string& key, std::string* value,
              const std::map<std::string, std::string>& vars);

  bool read_global(const toml::table& root, Config* c);
  bool read_servers(const toml::table& root, Config* c);
  bool read_server(const toml::table& t, const std::string& where, Server* s);
  bool read_mural(const toml::table& root, Config* c);
  bool read_application(const toml::table& root, Config* c);
  // A chain: an array of tables {spu = NAME, option = value, ...}.
  bool read_chain(const toml::node& n, const std::string& where,
                  const std::map<std::string, std::string>& vars, std::vector<ChainEntry>* out,
                  std::vector<int>* lines);
  // `at` is the node naming the SPU, or null for an SPU the file implies (then `line`).
  bool module(const std::string& name, const toml::node* at, int line, const std::string& key,
              const SpuDescriptor** out);
  bool option_text(const SpuDescriptor* d, const std::string& spu, const toml::node& v,
                   const std::string& key, const std::string& option, std::string* text);
  bool check_terminals(const std::vector<ChainEntry>& chain, const std::vector<int>& lines,
                       const std::string& where);
  bool apply_frame_options(const toml::table& t, const std::string& where, Server* s);

  std::string file_;
  const LoadOptions& options_;
  std::string* error_;
  std::string spu_dir_;
  std::string out_dir_;
  std::string config_dir_;
  std::map<std::string, SpuModule> modules_;
};

bool Loader::check_keys(const toml::table& t, const std::string& where,
                        const std::vector<std::string>& allowed) {
  for (auto&& [k, v] : t) {
    std::string key(k.str());
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      return fail(&v, where.empty() ? key : where + "." + key,
                  "unknown key; " + (where.empty() ? std::string("the top level") : where) +
                      " may have: " + join(allowed, ", "));
    }
  }
  return true;
}

bool Loader::expand(const toml::node& at, const std::string& key, std::string* value,
                    const std::map<std::string, std::string>& vars) {
  std::string out;
  std::size_t i = 0;
  const std::string& s = *value;
  while (i < s.size()) {
    std::size_t open = s.find("${", i);
    if (open == std::string::npos) {
      out += s.substr(i);
      break;
    }
    out += s.substr(i, open - i);
    std::size_t close = s.find('}', open);
    if (close == std::string::npos) {
      return fail(&at, key, "'${' without a closing '}'");
    }
    std::string name = s.substr(open + 2, close - open - 2);
    auto it = vars.find(name);
    if (it == vars.end()) {
      std::vector<std::string> names;
      for (const auto& [n, _] : vars) names.push_back("${" + n + "}");
      return fail(&at, key,
                  "unknown variable ${" + name + "}; here there are " + join(names, ", "));
    }
    out += it->second;
    i = close + 1;
  }
  *value = out;
  return true;
}

bool Loader::get_string(const toml::table& t, const std::string& where, const char* key,
                        std::string* out, const std::map<std::string, std::string>& vars) {
  const toml::node* n = t.get(key);
  if (!n) return true;
  std::string full = where.empty() ? std::string(key) : where + "." + key;
  const auto* s = n->as_string();
  if (!s) return fail(n, full, std::string("expected a string (in quotes), got ") + type_name(*n));
  *out = s->get();
  return expand(*n, full, out, vars);
}

bool Loader::get_int(const toml::table& t, const std::string& where, const char* key, long long lo,
                     long long hi, int* out) {
  const toml::node* n = t.get(key);
  if (!n) return true;
  std::string full = where.empty() ? std::string(key) : where + "." + key;
  const auto* i = n->as_integer();
  if (!i) return fail(n, full, std::string("expected an integer, got ") + type_name(*n));
  if (i->get() < lo || i->get() > hi) {
    return fail(n, full,
                "out of range; allowed " + std::to_string(lo) + " to " + std::to_string(hi));
  }
  *out = static_cast<int>(i->get());
  return true;
}

bool Loader::get_table(const toml::table& t, const char* key, const toml::table** out) {
  *out = nullptr;
  const toml::node* n = t.get(key);
  if (!n) return true;
  *out = n->as_table();
  if (!*out) return fail(n, key, std::string("expected a table, got ") + type_name(*n));
  return true;
}

bool Loader::module(const std::string& name, const toml::node* at, int line, const std::string& key,
                    const SpuDescriptor** out) {
  auto it = modules_.find(name);
  if (it == modules_.end()) {
    SpuModule m;
    std::string why;
    if (!load_spu_module(spu_dir_, name, &m, &why)) return fail(at, key, why, line);
    it = modules_.emplace(name, m).first;
  }
  *out = it->second.descriptor;
  return true;
}

bool Loader::option_text(const SpuDescriptor* d, const std::string& spu, const toml::node& v,
                         const std::string& key, const std::string& option, std::string* text) {
  const OptionSpec* spec = nullptr;
  if (d) {
    std::vector<std::string> names;
    for (std::size_t i = 0; i < d->option_count; ++i) {
      names.push_back(d->options[i].name);
      if (option == d->options[i].name) spec = &d->options[i];
    }
    if (!spec) {
      return fail(&v, key,
                  "SPU '" + spu + "' has no option '" + option + "' (its options: " +
                      (names.empty() ? std::string("none") : join(names, ", ")) + ")");
    }
  }
  const char* want = nullptr;
  switch (v.type()) {
    case toml::node_type::string:
      *text = v.as_string()->get();
      if (spec && spec->type != OptionType::kString && spec->type != OptionType::kEnum)
        want = option_type_name(spec->type);
      break;
    case toml::node_type::integer:
      *text = std::to_string(v.as_integer()->get());
      if (spec && spec->type != OptionType::kInt && spec->type != OptionType::kFloat)
        want = option_type_name(spec->type);
      break;
    case toml::node_type::floating_point: {
      char buf[64];
      auto r = std::to_chars(buf, buf + sizeof buf, v.as_floating_point()->get());
      *text = std::string(buf, r.ptr);
      if (spec && spec->type != OptionType::kFloat) want = option_type_name(spec->type);
      break;
    }
    case toml::node_type::boolean:
      *text = v.as_boolean()->get() ? "true" : "false";
      if (spec && spec->type != OptionType::kBool) want = option_type_name(spec->type);
      break;
    default:
      return fail(&v, key,
                  std::string("an SPU option is a string, number or boolean, not ") + type_name(v));
  }
  if (want) {
    std::string how = spec->type == OptionType::kEnum
                          ? std::string(" (one of ") + spec->choices + ", in quotes)"
                      : spec->type == OptionType::kString ? std::string(" (in quotes)")
                                                          : std::string();
    return fail(
        &v, key,
        "SPU '" + spu + "' option '" + option + "' is " +
            (spec->type == OptionType::kInt || spec->type == OptionType::kEnum ? "an " : "a ") +
            want + how + ", not " + type_name(v));
  }
  if (text->find('\n') != std::string::npos) {
    return fail(&v, key, "an SPU option value cannot contain a line break");
  }
  return true;
}

bool Loader::read_chain(const toml::node& n, const std::string& where,
                        const std::map<std::string, std::string>& vars,
                        std::vector<ChainEntry>* out, std::vector<int>* lines) {
  const toml::array* a = n.as_array();
  if (!a) {
    return fail(
        &n, where,
        std::string("expected an array of SPUs like [{ spu = \"render\" }], got ") + type_name(n));
  }
  out->clear();
  lines->clear();
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    std::string at = where + "[" + std::to_string(i) + "]";
    const toml::table* t = e.as_table();
    if (!t) {
      return fail(&e, at,
                  std::string("expected a table like { spu = \"render\" }, got ") + type_name(e));
    }
    const toml::node* name = t->get("spu");
    if (!name) return fail(nullptr, at + ".spu", "is missing (which SPU is this?)", line_of(e));
    if (!name->is_string()) {
      return fail(name, at + ".spu", std::string("expected a string, got ") + type_name(*name));
    }
    ChainEntry entry{name->as_string()->get(), {}};
    const SpuDescriptor* d = nullptr;
    if (options_.check_spus && !module(entry.name, name, 0, at + ".spu", &d)) return false;
    for (auto&& [k, v] : *t) {
      std::string opt(k.str());
      if (opt == "spu") continue;
      std::string key = at + "." + opt;
      std::string text;
      if (!option_text(d, entry.name, v, key, opt, &text)) return false;
      if (v.is_string() && !expand(v, key, &text, vars)) return false;
      // The faker takes its chain from CR_SPU_OPTIONS, whose items ';' separates.
      if (where.rfind("application", 0) == 0 && text.find(';') != std::string::npos) {
        return fail(&v, key, "an application-side option value cannot contain ';'");
      }
      if (d) {
        // The value itself (enum choices, number syntax) is checked by the loader's own
        // parser, so what loads here loads in the chain.
        OptionValues values;
        std::string why;
        if (!values.parse(entry.name, d->options, d->option_count, {{opt, text}}, &why))
          return fail(&v, key, why);
      }
      entry.settings[opt] = text;
    }
    out->push_back(std::move(entry));
    lines->push_back(line_of(e));
  }
  return true;
}

bool Loader::check_terminals(const std::vector<ChainEntry>& chain, const std::vector<int>& lines,
                             const std::string& where) {
  if (!options_.check_spus) return true;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    bool terminal = modules_.at(chain[k].name).descriptor->terminal;
    std::string key = where + "[" + std::to_string(k) + "].spu";
    if (terminal && k + 1 < chain.size()) {
      return fail(nullptr, key,
                  "SPU '" + chain[k].name +
                      "' handles every call itself and must be last in the chain, but '" +
                      chain[k + 1].name + "' follows it",
                  lines[k]);
    }
    if (!terminal && k + 1 == chain.size()) {
      return fail(nullptr, key,
                  "the chain ends in '" + chain[k].name +
                      "', which passes calls on; end it with an SPU that handles them "
                      "(render on a server; passthrough or null for a local run)",
                  lines[k]);
    }
  }
  return true;
}

bool Loader::read_global(const toml::table& root, Config* c) {
  const toml::table* g = nullptr;
  if (!get_table(root, "global", &g)) return false;
  std::map<std::string, std::string> vars = {{"CONFIG_DIR", c->config_dir}, {"OUT", out_dir_}};
  if (g) {
    if (!check_keys(*g, "global", {"secret_file", "log_level", "spu_dir", "insecure"}))
      return false;
    if (!get_string(*g, "global", "secret_file", &c->global.secret_file, vars)) return false;
    if (const toml::node* n = g->get("insecure")) {
      const auto* b = n->as_boolean();
      if (!b)
        return fail(n, "global.insecure",
                    std::string("expected true or false, got ") + type_name(*n));
      c->global.insecure = b->get();
    }
    if (!get_string(*g, "global", "log_level", &c->global.log_level, vars)) return false;
    if (!get_string(*g, "global", "spu_dir", &c->global.spu_dir, vars)) return false;
    const std::vector<std::string> levels = {"error", "warn", "info", "debug"};
    if (!c->global.log_level.empty() &&
        std::find(levels.begin(), levels.end(), c->global.log_level) == levels.end()) {
      return fail(g->get("log_level"), "global.log_level",
                  "unknown level; allowed: " + join(levels, ", "));
    }
  }
  c->global.secret_file = absolute_path(c->global.secret_file);
  const char* env = std::getenv("CR_SPU_DIR");
  if (!options_.spu_dir.empty()) {
    spu_dir_ = options_.spu_dir;
  } else if (env && *env) {
    spu_dir_ = env;
  } else if (!c->global.spu_dir.empty()) {
    spu_dir_ = c->global.spu_dir;
  } else {
    spu_dir_ = default_spu_dir();
  }
  c->global.spu_dir = absolute_path(spu_dir_);
  spu_dir_ = c->global.spu_dir;
  return true;
}

bool Loader::apply_frame_options(const toml::table& t, const std::string& where, Server* s) {
  static const char* const kFrameKeys[] = {"frame_dir", "frame_every", "frame_prefix"};
  int renders = 0;
  for (const ChainEntry& e : s->chain) renders += e.name == "render";
  for (const char* key : kFrameKeys) {
    const toml::node* n = t.get(key);
    if (!n) continue;
    std::string full = where + "." + key;
    if (renders == 0) {
      return fail(n, full, "the server's chain has no render SPU to write frames");
    }
    for (const ChainEntry& e : s->chain) {
      if (e.name == "render" && e.settings.count(key)) {
        return fail(n, full,
                    std::string("also set as render.") + key +
                        " in the server's chain; say it in one place");
      }
    }
    std::string text;
    if (std::string(key) == "frame_every") {
      int every = 1;
      if (!get_int(t, where, key, 1, 1000000, &every)) return false;
      text = std::to_string(every);
    } else {
      if (!get_string(t, where, key, &text,
                      {{"CONFIG_DIR", config_dir_}, {"OUT", out_dir_}, {"SERVER", s->name}}))
        return false;
      if (std::string(key) == "frame_dir") text = absolute_path(text);
      if (std::string(key) == "frame_prefix" &&
          (text.empty() || text.find('/') != std::string::npos)) {
        return fail(n, full, "a file name prefix, not empty and without '/'");
      }
    }
    for (ChainEntry& e : s->chain) {
      if (e.name == "render") e.settings[key] = text;
    }
  }
  // Frames go to OUT/frames when crlaunch is given --out and the file says nothing.
  for (ChainEntry& e : s->chain) {
    if (e.name != "render") continue;
    if (!e.settings.count("frame_dir") && !options_.out_dir.empty())
      e.settings["frame_dir"] = absolute_path(options_.out_dir + "/frames");
    if (e.settings.count("frame_dir")) {
      e.settings["frame_dir"] = absolute_path(e.settings["frame_dir"]);
      s->frame_dir = e.settings["frame_dir"];
    }
    if (e.settings.count("frame_prefix")) s->frame_prefix = e.settings["frame_prefix"];
  }
  return true;
}

bool Loader::read_server(const toml::table& t, const std::string& where, Server* s) {
  if (!check_keys(
          t, where,
          {"name", "host", "transport", "port", "listen", "path", "display", "chain", "frame_dir",
           "frame_every", "frame_prefix", "deadlock_timeout", "max_clients", "client_memory_mb"}))
    return false;
  s->line = line_of(t);
  const toml::node* name = t.get("name");
  if (!name) return fail(nullptr, where + ".name", "is missing (every server has a name)", s->line);
  if (!get_string(t, where, "name", &s->name, {})) return false;
  if (s->name.empty() || !std::all_of(s->name.begin(), s->name.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
      })) {
    return fail(name, where + ".name", "a name of letters, digits, '_', '-' and '.'");
  }
  std::map<std::string, std::string> vars = {
      {"CONFIG_DIR", config_dir_}, {"OUT", out_dir_}, {"SERVER", s->name}};
  s->host = "localhost";
  if (!get_string(t, where, "host", &s->host, vars)) return false;
  if (s->host.empty()) return fail(t.get("host"), where + ".host", "a host name or address");
  s->local = is_local_host(s->host);
  std::string transport = "tcp";
  if (!get_string(t, where, "transport", &transport, {})) return false;
  if (transport == "tcp") {
    s->transport = Transport::kTcp;
  } else if (transport == "unix") {
    s->transport = Transport::kUnix;
  } else if (transport == "file") {
    s->transport = Transport::kFile;
  } else {
    return fail(t.get("transport"), where + ".transport",
                "unknown transport; allowed: tcp, unix, file (a recording)");
  }
  if (!get_int(t, where, "port", 0, 65535, &s->port)) return false;
  if (!get_string(t, where, "listen", &s->listen, vars)) return false;
  if (!get_string(t, where, "path", &s->path, vars)) return false;
  if (!get_string(t, where, "display", &s->display, vars)) return false;
  if (!get_int(t, where, "deadlock_timeout", 0, 86400, &s->deadlock_timeout)) return false;
  if (!get_int(t, where, "max_clients", 1, 4096, &s->max_clients)) return false;
  if (!get_int(t, where, "client_memory_mb", 1, 1 << 24, &s->client_memory_mb)) return false;
  if (s->transport == Transport::kTcp) {
    if (t.get("path")) {
      return fail(t.get("path"), where + ".path", "only for transport \"unix\" or \"file\"");
    }
    if (s->listen.empty()) s->listen = s->local ? "127.0.0.1" : s->host;
  } else {
    for (const char* k : {"port", "listen"}) {
      if (t.get(k)) {
        return fail(
            t.get(k), where + "." + k,
            std::string("only for transport \"tcp\", this server's is \"") + transport + "\"");
      }
    }
    if (s->path.empty()) {
      return fail(nullptr, where + ".path",
                  std::string("is missing: transport \"") + transport + "\" needs " +
                      (s->transport == Transport::kUnix ? "the socket's path"
                                                        : "the recording's file name"),
                  s->line);
    }
    s->path = absolute_path(s->path);
    if (s->transport == Transport::kUnix && !s->local) {
      return fail(t.get("transport"), where + ".transport",
                  "a unix socket only reaches programs on its own machine, and host \"" + s->host +
                      "\" is another one; use tcp");
    }
  }
  std::vector<int> lines;
  if (const toml::node* chain = t.get("chain")) {
    if (!read_chain(*chain, where + ".chain", vars, &s->chain, &lines)) return false;
    if (s->chain.empty()) {
      return fail(chain, where + ".chain", "a server needs at least one SPU (render)");
    }
  } else {
    s->chain = {{"render", {}}};
    lines = {s->line};
    const SpuDescriptor* d = nullptr;
    if (options_.check_spus &&
        !module("render", nullptr, s->line, where + ".chain (default: render)", &d))
      return false;
  }
  if (!check_terminals(s->chain, lines, where + ".chain")) return false;
  return apply_frame_options(t, where, s);
}

bool Loader::read_servers(const toml::table& root, Config* c) {
  const toml::node* n = root.get("server");
  if (!n) return true;
  const toml::array* a = n->as_array();
  if (!a) {
    return fail(n, "server",
                std::string("expected [[server]] tables (an array), got ") + type_name(*n));
  }
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    std::string where = "server[" + std::to_string(i) + "]";
    const toml::table* t = e.as_table();
    if (!t) return fail(&e, where, std::string("expected a table, got ") + type_name(e));
    Server s;
    if (!read_server(*t, where, &s)) return false;
    for (const Server& o : c->servers) {
      if (o.name == s.name) {
        return fail(t->get("name"), where + ".name",
                    "a server of this name is already defined on line " + std::to_string(o.line));
      }
      bool same_port = s.transport == Transport::kTcp && o.transport == Transport::kTcp &&
                       s.port != 0 && s.port == o.port && s.host == o.host;
      bool same_path =
          s.transport != Transport::kTcp && s.transport == o.transport && s.path == o.path;
      if (same_port || same_path) {
        return fail(t->get(same_port ? "port" : "path"), where + (same_port ? ".port" : ".path"),
                    "server '" + o.name + "' (line " + std::to_string(o.line) +
                        ") uses it too; port 0 lets the system choose a free one");
      }
    }
    c->servers.push_back(std::move(s));
  }
  return true;
}

bool Loader::read_mural(const toml::table& root, Config* c) {
  const toml::table* m = nullptr;
  if (!get_table(root, "mural", &m)) return false;
  if (!m) return true;
  if (!check_keys(*m, "mural", {"width", "height", "tiles"})) return false;
  if (!get_int(*m, "mural", "width", 1, 1 << 20, &c->mural.width)) return false;
  if (!get_int(*m, "mural", "height", 1, 1 << 20, &c->mural.height)) return false;
  const toml::node* tn = m->get("tiles");
  if (!tn) return fail(nullptr, "mural.tiles", "is missing (which server shows what)", line_of(*m));
  const toml::array* a = tn->as_array();
  if (!a || a->empty()) {
    return fail(tn, "mural.tiles",
                "expected tiles like [{ server = \"wall0\", x = 0, y = 0, width = 512, "
                "height = 384 }]");
  }
  std::vector<std::string> names;
  for (const Server& s : c->servers) names.push_back(s.name);
  std::vector<int> lines;
  int right = 0, bottom = 0;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    std::string where = "mural.tiles[" + std::to_string(i) + "]";
    const toml::table* t = e.as_table();
    if (!t) return fail(&e, where, std::string("expected a table, got ") + type_name(e));
    if (!check_keys(*t, where, {"server", "x", "y", "width", "height"})) return false;
    for (const char* k : {"server", "x", "y", "width", "height"}) {
      if (!t->get(k)) return fail(nullptr, where + "." + k, "is missing", line_of(e));
    }
    std::string server;
    if (!get_string(*t, where, "server", &server, {})) return false;
    Tile tile;
    tile.server = c->find_server(server);
    if (tile.server < 0) {
      return fail(t->get("server"), where + ".server",
                  "no [[server]] has this name (servers: " +
                      (names.empty() ? std::string("none") : join(names, ", ")) + ")");
    }
    if (!get_int(*t, where, "x", 0, 1 << 20, &tile.x) ||
        !get_int(*t, where, "y", 0, 1 << 20, &tile.y) ||
        !get_int(*t, where, "width", 1, 16384, &tile.width) ||
        !get_int(*t, where, "height", 1, 16384, &tile.height))
      return false;
    int r = tile.x + tile.width, b = tile.y + tile.height;
    if ((c->mural.width && r > c->mural.width) || (c->mural.height && b > c->mural.height)) {
      return fail(nullptr, where,
                  "the tile (" + std::to_string(tile.x) + "," + std::to_string(tile.y) + " to " +
                      std::to_string(r) + "," + std::to_string(b) + ") reaches outside the " +
                      std::to_string(c->mural.width) + "x" + std::to_string(c->mural.height) +
                      " mural",
                  line_of(e));
    }
    for (std::size_t j = 0; j < c->mural.tiles.size(); ++j) {
      const Tile& o = c->mural.tiles[j];
      if (tile.x < o.x + o.width && o.x < r && tile.y < o.y + o.height && o.y < b) {
        return fail(nullptr, where,
                    "the tile overlaps mural.tiles[" + std::to_string(j) + "] (line " +
                        std::to_string(lines[j]) + "); tiles may not overlap",
                    line_of(e));
      }
    }
    right = std::max(right, r);
    bottom = std::max(bottom, b);
    c->mural.tiles.push_back(tile);
    lines.push_back(line_of(e));
  }
  if (!c->mural.width) c->mural.width = right;
  if (!c->mural.height) c->mural.height = bottom;
  for (std::size_t i = 0; i < c->servers.size(); ++i) {
    bool used = std::any_of(c->mural.tiles.begin(), c->mural.tiles.end(),
                            [i](const Tile& t) { return t.server == static_cast<int>(i); });
    if (!used) {
      return fail(nullptr, "server[" + std::to_string(i) + "]",
                  "server '" + c->servers[i].name + "' shows no tile of mural.tiles",
                  c->servers[i].line);
    }
  }
  return true;
}

bool Loader::read_application(const toml::table& root, Config* c) {
  const toml::table* a = nullptr;
  if (!get_table(root, "application", &a)) return false;
  std::vector<ChainEntry>& chain = c->application.chain;
  std::vector<int> lines;
  int app_line = a ? line_of(*a) : 1;
  if (a) {
    if (!check_keys(*a, "application", {"chain", "processes"})) return false;
    if (!get_int(*a, "application", "processes", 1, 1024, &c->application.processes)) return false;
    // ${RANK} and ${SIZE} stay as written here; chain_for_rank() fills them per process.
    std::map<std::string, std::string> vars = {
        {"CONFIG_DIR", c->config_dir}, {"OUT", out_dir_}, {"RANK", "${RANK}"}, {"SIZE", "${SIZE}"}};
    if (const toml::node* n = a->get("chain")) {
      if (!read_chain(*n, "application.chain", vars, &chain, &lines)) return false;
    }
  }
  if (c->servers.empty()) {
    if (chain.empty()) {
      return fail(nullptr, "",
                  "nothing to run: no [[server]], and no application.chain ending in an SPU "
                  "that handles the calls locally (passthrough, null)",
                  app_line);
    }
    for (std::size_t k = 0; k < chain.size(); ++k) {
      if (chain[k].name == kPackSpu || chain[k].name == kTilesortSpu) {
        return fail(nullptr, "application.chain[" + std::to_string(k) + "].spu",
                    "'" + chain[k].name + "' sends to servers, but the file has no [[server]]",
                    lines[k]);
      }
    }
    return check_terminals(chain, lines, "application.chain");
  }
  if (c->servers.size() > 1 && !c->is_wall()) {
    return fail(nullptr, "",
                std::to_string(c->servers.size()) +
                    " servers but no mural.tiles: with more than one server, say which tile "
                    "each shows",
                c->servers[1].line);
  }
  std::string terminal = c->is_wall() ? kTilesortSpu : kPackSpu;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    std::string key = "application.chain[" + std::to_string(k) + "]";
    bool last = k + 1 == chain.size();
    bool is_terminal = chain[k].name == terminal ||
                       (options_.check_spus && modules_.at(chain[k].name).descriptor->terminal);
    if (is_terminal && !(last && chain[k].name == terminal)) {
      return fail(nullptr, key + ".spu",
                  "'" + chain[k].name + "' handles every call itself; the application chain " +
                      "of this file ends in " + terminal + " (added when not written)" +
                      (c->is_wall() ? ", because mural.tiles makes it a wall"
                                    : ", because it has one server and no mural"),
                  lines[k]);
    }
    if (last && chain[k].name == terminal) {
      for (const auto& [opt, _] : chain[k].settings) {
        auto it = launcher_owned().find(terminal + "." + opt);
        if (it != launcher_owned().end()) {
          return fail(nullptr, key + "." + opt,
                      "set by crlaunch from " + it->second + "; leave it out", lines[k]);
        }
      }
    }
  }
  if (chain.empty() || chain.back().name != terminal) {
    const SpuDescriptor* d = nullptr;
    if (options_.check_spus &&
        !module(terminal, nullptr, app_line, "application.chain (ends in " + terminal + ")", &d))
      return false;
    chain.push_back({terminal, {}});
  }
  return true;
}

bool Loader::run(const std::string& text, Config* c) {
  toml::table root;
  try {
    root = toml::parse(text, file_);
  } catch (const toml::parse_error& e) {
    *error_ = file_ + ":" + std::to_string(e.source().begin.line) + ":" +
              std::to_string(e.source().begin.column) +
              ": TOML syntax error: " + std::string(e.description());
    return false;
  }
  c->path = file_;
  std::error_code ec;
  std::filesystem::path dir = std::filesystem::path(file_).parent_path();
  if (dir.empty()) dir = ".";
  c->config_dir = std::filesystem::absolute(dir, ec).lexically_normal().string();
  if (c->config_dir.size() > 1 && c->config_dir.back() == '/') c->config_dir.pop_back();
  out_dir_ = options_.out_dir.empty() ? "." : options_.out_dir;
  config_dir_ = c->config_dir;
  if (!check_keys(root, "", {"global", "mural", "server", "application"})) return false;
  return read_global(root, c) && read_servers(root, c) && read_mural(root, c) &&
         read_application(root, c);
}

}  // namespace

bool parse(const std::string& text, const std::string& path, const LoadOptions& options,
           Config* out, std::string* error) {
  *out = Config{};
  return Loader(path, options, error).run(text, out);
}

bool load(const std::string& path, const LoadOptions& options, Config* out, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot read the configuration file (" +
             (std::filesystem::exists(path) ? "permission denied" : "no such file") + ")";
    return false;
  }
  std::stringstream s;
  s << in.rdbuf();
  return parse(s.str(), path, options, out, error);
}

std::string tiles_spec(const Mural& mural) {
  std::vector<std::string> parts;
  for (const Tile& t : mural.tiles) {
    parts.push_back(std::to_string(t.server) + ":" + std::to_string(t.x) + "," +
                    std::to_string(t.y) + "," + std::to_string(t.width) + "," +
                    std::to_string(t.height));
  }
  return join(parts, ";");
}

std::vector<std::pair<std::string, std::string>> terminal_options(
    const Config& config, const std::vector<std::string>& addresses) {
  std::vector<std::pair<std::string, std::string>> out;
  if (config.servers.empty()) return out;
  if (config.is_wall()) {
    out.emplace_back("servers", join(addresses, ","));
    // '/' separates tiles here: CR_SPU_OPTIONS, which carries these, splits items on ';'.
    std::string tiles = tiles_spec(config.mural);
    std::replace(tiles.begin(), tiles.end(), ';', '/');
    out.emplace_back("tiles", tiles);
    out.emplace_back(
        "mural", std::to_string(config.mural.width) + "x" + std::to_string(config.mural.height));
  } else {
    out.emplace_back("server", addresses.empty() ? std::string() : addresses[0]);
  }
  if (!config.global.secret_file.empty())
    out.emplace_back("secret_file", config.global.secret_file);
  return out;
}

std::vector<ChainEntry> chain_for_rank(const std::vector<ChainEntry>& chain, int rank, int size) {
  std::vector<ChainEntry> out = chain;
  auto replace = [](std::string* s, const std::string& from, const std::string& to) {
    for (std::size_t p = s->find(from); p != std::string::npos; p = s->find(from, p + to.size()))
      s->replace(p, from.size(), to);
  };
  for (ChainEntry& e : out) {
    for (auto& [_, v] : e.settings) {
      replace(&v, "${RANK}", std::to_string(rank));
      replace(&v, "${SIZE}", std::to_string(size));
    }
  }
  return out;
}

}  // namespace tessera::config
