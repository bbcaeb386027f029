#include "perf_core.h"

#include <algorithm>
#include <cstdio>

namespace tessera::perf {
namespace {

bool starts(std::string_view s, std::string_view p) {
  return s.substr(0, p.size()) == p;
}
bool has(std::string_view s, std::string_view p) {
  return s.find(p) != std::string_view::npos;
}
bool lower(char c) {
  return c >= 'a' && c <= 'z';
}
bool digit(char c) {
  return c >= '0' && c <= '9';
}
bool vendor_suffix(std::string_view s) {
  for (char c : s)
    if (!((c >= 'A' && c <= 'Z') || digit(c))) return false;
  return true;
}

// What may follow an attribute name (Color, Vertex, ...) in a command that sets that
// attribute: nothing (EdgeFlag), a size (Color3f), a packed or integer form (VertexAttribI4i,
// ColorP3ui), a type alone (Indexub, FogCoordf), then a vendor suffix.
bool attribute_tail(std::string_view r) {
  if (r.empty() || digit(r[0])) return true;
  if ((r[0] == 'I' || r[0] == 'L' || r[0] == 'P') && r.size() > 1 && digit(r[1])) return true;
  std::size_t i = 0;
  while (i < r.size() && lower(r[i])) ++i;
  if (i < r.size() && digit(r[i])) return i > 0;
  return vendor_suffix(r.substr(i));
}

// "Tex" that is not the start of "TexCoord" (a vertex attribute, not texture state).
bool texture_word(std::string_view b) {
  for (std::size_t at = b.find("Tex"); at != std::string_view::npos; at = b.find("Tex", at + 1))
    if (b.substr(at, 8) != "TexCoord") return true;
  return false;
}

bool buffer_object(std::string_view b) {
  if (!has(b, "Buffer")) return false;
  for (std::string_view other : {"Framebuffer", "Renderbuffer", "DrawBuffer", "ReadBuffer",
                                 "SelectBuffer", "FeedbackBuffer"})
    if (has(b, other)) return false;
  // glClearBufferfv/iv/uiv/fi clear a framebuffer's buffer; ClearBufferData is a buffer object.
  if (starts(b, "ClearBuffer") && b.size() > 11 && lower(b[11])) return false;
  return true;
}

bool geometry(std::string_view b) {
  if (b == "Begin" || b == "End") return true;
  if ((starts(b, "Draw") && !starts(b, "DrawBuffer")) || starts(b, "MultiDraw")) return true;
  if (has(b, "Pointer")) return true;
  for (std::string_view p : {"ArrayElement", "EvalMesh", "Bitmap", "CopyPixels"})
    if (starts(b, p)) return true;
  if (starts(b, "Rect") && b.size() > 4 && (digit(b[4]) || lower(b[4]))) return true;
  // Longer names first: VertexAttrib before Vertex, SecondaryColor before Color.
  for (std::string_view p :
       {"SecondaryColor", "MultiTexCoord", "VertexAttrib", "TexCoord", "FogCoord", "EdgeFlag",
        "EvalCoord", "EvalPoint", "Vertex", "Color", "Normal", "Index"}) {
    if (starts(b, p)) return attribute_tail(b.substr(p.size()));
  }
  return false;
}

}  // namespace

const char* category_name(int c) {
  static const char* const kNames[kCategoryCount] = {"geometry", "state", "texture", "display_list",
                                                     "buffer",   "query", "sync",    "window"};
  return c >= 0 && c < kCategoryCount ? kNames[c] : "state";
}

Category category_of(std::string_view name, std::uint32_t flags, std::string_view registry) {
  if ((flags & CommandInfo::kGlx) || registry == "CR_window_system") return kWindow;
  std::string_view b = name.size() > 2 ? name.substr(2) : name;  // without gl / cr
  for (std::string_view l : {"NewList", "EndList", "CallList", "CallLists", "GenLists",
                             "DeleteLists", "IsList", "ListBase"})
    if (b == l) return kDisplayList;
  if (starts(b, "ListParameter") || starts(b, "GetListParameter")) return kDisplayList;
  if (b == "Finish" || b == "Flush") return kSync;
  for (std::string_view w : {"Barrier", "Semaphore", "Fence", "Sync"})
    if (has(b, w)) return kSync;
  if (starts(b, "Get") || starts(b, "Is") || starts(b, "Are") || has(b, "Quer") ||
      (starts(b, "Read") && has(b, "Pixels")))
    return kQuery;
  if (texture_word(b) || has(b, "Sampler") || has(b, "Mipmap")) return kTexture;
  if (buffer_object(b)) return kBuffer;
  if (geometry(b)) return kGeometry;
  return kState;
}

VertexRole vertex_role(std::string_view name) {
  if (starts(name, "glArrayElement")) return VertexRole::kVertex;
  if (starts(name, "glVertexAttrib")) {
    std::string_view r = name.substr(14);
    if (!r.empty() && (r[0] == 'I' || r[0] == 'L' || r[0] == 'P')) r.remove_prefix(1);
    return !r.empty() && digit(r[0]) ? VertexRole::kAttrib : VertexRole::kNone;
  }
  if (starts(name, "glVertex")) {
    std::string_view r = name.substr(8);
    if (!r.empty() && r[0] == 'P') r.remove_prefix(1);
    return !r.empty() && digit(r[0]) ? VertexRole::kVertex : VertexRole::kNone;
  }
  return VertexRole::kNone;
}

const char* draw_kind_name(int k) {
  static const char* const kNames[kDrawKindCount] = {"immediate", "arrays", "indexed",
                                                     "instanced", "list",   "compiled"};
  return kNames[k];
}

int mode_index(GLenum mode) {
  return mode <= 0xE ? static_cast<int>(mode) : kModeCount - 1;
}

const char* mode_name(int i) {
  static const char* const kNames[kModeCount] = {"GL_POINTS",
                                                 "GL_LINES",
                                                 "GL_LINE_LOOP",
                                                 "GL_LINE_STRIP",
                                                 "GL_TRIANGLES",
                                                 "GL_TRIANGLE_STRIP",
                                                 "GL_TRIANGLE_FAN",
                                                 "GL_QUADS",
                                                 "GL_QUAD_STRIP",
                                                 "GL_POLYGON",
                                                 "GL_LINES_ADJACENCY",
                                                 "GL_LINE_STRIP_ADJACENCY",
                                                 "GL_TRIANGLES_ADJACENCY",
                                                 "GL_TRIANGLE_STRIP_ADJACENCY",
                                                 "GL_PATCHES",
                                                 "other"};
  return kNames[i];
}

std::uint64_t primitives(GLenum mode, std::uint64_t n) {
  switch (mode) {
    case 0x0:  // points
      return n;
    case 0x1:  // lines
      return n / 2;
    case 0x2:  // line loop: the closing segment too
      return n >= 2 ? n : 0;
    case 0x3:
      return n >= 2 ? n - 1 : 0;
    case 0x4:
      return n / 3;
    case 0x5:
    case 0x6:
      return n >= 3 ? n - 2 : 0;
    case 0x7:
      return n / 4;
    case 0x8:
      return n >= 4 ? n / 2 - 1 : 0;
    case 0x9:
      return n >= 3 ? 1 : 0;
    case 0xA:
      return n / 4;
    case 0xB:
      return n >= 4 ? n - 3 : 0;
    case 0xC:
      return n / 6;
    case 0xD:
      return n >= 6 ? (n - 4) / 2 : 0;
  }
  return 0;
}

const char* timer_name(int t) {
  static const char* const kNames[kTimerCount] = {"swap",    "finish",    "flush",
                                                  "barrier", "semaphore", "sync"};
  return kNames[t];
}

void DrawCounts::add(const DrawCounts& o) {
  for (int k = 0; k < kDrawKindCount; ++k) {
    for (int m = 0; m < kModeCount; ++m) {
      vertices[k][m] += o.vertices[k][m];
      primitives[k][m] += o.primitives[k][m];
    }
  }
}

void Counters::add(const Counters& o) {
  for (std::size_t i = 0; i < calls.size(); ++i) calls[i] += o.calls[i];
  draws.add(o.draws);
  for (int op = 0; op < 2; ++op)
    for (int d = 0; d < 3; ++d) texture_bytes[op][d] += o.texture_bytes[op][d];
  lists_defined += o.lists_defined;
  lists_called += o.lists_called;
  buffer_data += o.buffer_data;
  buffer_subdata += o.buffer_subdata;
  buffer_allocated += o.buffer_allocated;
  pixels_draw += o.pixels_draw;
  pixels_read += o.pixels_read;
  frames += o.frames;
  for (int t = 0; t < kTimerCount; ++t) time_ns[t] += o.time_ns[t];
}

void Counters::clear() {
  // Keeps the per-command vector's memory: clearing happens at every dump.
  std::vector<std::uint64_t> keep = std::move(calls);
  std::fill(keep.begin(), keep.end(), 0);
  Counters empty;
  empty.calls = std::move(keep);
  *this = std::move(empty);
}

std::vector<ConnectionCounters> difference(const std::vector<ConnectionCounters>& now,
                                           const std::vector<ConnectionCounters>& before) {
  std::vector<ConnectionCounters> d = now;
  for (std::size_t i = 0; i < d.size() && i < before.size(); ++i) {
    const ConnectionCounters& b = before[i];
    d[i].messages_sent -= b.messages_sent;
    d[i].messages_received -= b.messages_received;
    d[i].bytes_sent_raw -= b.bytes_sent_raw;
    d[i].bytes_sent_wire -= b.bytes_sent_wire;
    d[i].bytes_received_raw -= b.bytes_received_raw;
    d[i].bytes_received_wire -= b.bytes_received_wire;
    d[i].parked_barrier_ns -= b.parked_barrier_ns;
    d[i].parked_semaphore_ns -= b.parked_semaphore_ns;
    d[i].parked_swap_ns -= b.parked_swap_ns;
  }
  return d;
}

void flatten(const Counters& c, const std::vector<Category>& categories,
             const std::vector<ConnectionCounters>& net, bool server_side, CounterList* out) {
  auto put = [&](std::string name, std::uint64_t v) {
    if (v) out->emplace_back(std::move(name), v);
  };
  std::uint64_t total = 0;
  std::uint64_t by_category[kCategoryCount] = {};
  for (std::size_t i = 0; i < c.calls.size(); ++i) {
    total += c.calls[i];
    by_category[categories[i]] += c.calls[i];
  }
  put("calls.total", total);
  for (int k = 0; k < kCategoryCount; ++k)
    put(std::string("calls.category.") + category_name(k), by_category[k]);

  // Drawn vertices: every kind but kCompiled, which only went into a list.
  std::uint64_t vertices = 0, prims = 0;
  for (int k = 0; k < kDrawKindCount; ++k) {
    if (k == kCompiled) continue;
    for (int m = 0; m < kModeCount; ++m) {
      vertices += c.draws.vertices[k][m];
      prims += c.draws.primitives[k][m];
    }
  }
  put("vertices.total", vertices);
  put("primitives.total", prims);
  for (int k = 0; k < kDrawKindCount; ++k) {
    for (int m = 0; m < kModeCount; ++m) {
      std::string suffix = std::string(draw_kind_name(k)) + "." + mode_name(m);
      put("vertices." + suffix, c.draws.vertices[k][m]);
      put("primitives." + suffix, c.draws.primitives[k][m]);
    }
  }
  static const char* const kOps[2] = {"image", "subimage"};
  for (int op = 0; op < 2; ++op)
    for (int d = 0; d < 3; ++d)
      put(std::string("texture.bytes.") + kOps[op] + "." + std::to_string(d + 1) + "d",
          c.texture_bytes[op][d]);
  put("lists.defined", c.lists_defined);
  put("lists.called", c.lists_called);
  put("buffer.bytes.data", c.buffer_data);
  put("buffer.bytes.subdata", c.buffer_subdata);
  put("buffer.bytes.allocated", c.buffer_allocated);
  put("pixels.bytes.draw", c.pixels_draw);
  put("pixels.bytes.read", c.pixels_read);

  ConnectionCounters sum;
  for (const ConnectionCounters& n : net) {
    sum.messages_sent += n.messages_sent;
    sum.messages_received += n.messages_received;
    sum.bytes_sent_raw += n.bytes_sent_raw;
    sum.bytes_sent_wire += n.bytes_sent_wire;
    sum.bytes_received_raw += n.bytes_received_raw;
    sum.bytes_received_wire += n.bytes_received_wire;
    sum.parked_barrier_ns += n.parked_barrier_ns;
    sum.parked_semaphore_ns += n.parked_semaphore_ns;
    sum.parked_swap_ns += n.parked_swap_ns;
  }
  auto put_net = [&](const std::string& prefix, const ConnectionCounters& n) {
    put(prefix + "bytes.in.raw", n.bytes_received_raw);
    put(prefix + "bytes.in.wire", n.bytes_received_wire);
    put(prefix + "bytes.out.raw", n.bytes_sent_raw);
    put(prefix + "bytes.out.wire", n.bytes_sent_wire);
    put(prefix + "messages.in", n.messages_received);
    put(prefix + "messages.out", n.messages_sent);
  };
  put_net("net.", sum);
  if (net.size() > 1)
    for (std::size_t i = 0; i < net.size(); ++i) put_net("net." + std::to_string(i) + ".", net[i]);
  // The answer of a round trip comes in on the app side and goes out on the server side.
  put("round_trips", server_side ? sum.messages_sent : sum.messages_received);

  // On the server a barrier, semaphore or combined swap blocks no call: the scheduler parks
  // the client's stream before the chain sees it, and says for how long.
  std::uint64_t time_ns[kTimerCount];
  for (int t = 0; t < kTimerCount; ++t) time_ns[t] = c.time_ns[t];
  time_ns[kTimeBarrier] += sum.parked_barrier_ns;
  time_ns[kTimeSemaphore] += sum.parked_semaphore_ns;
  time_ns[kTimeSwap] += sum.parked_swap_ns;
  for (int t = 0; t < kTimerCount; ++t) put(std::string("time_ns.") + timer_name(t), time_ns[t]);
  for (std::size_t i = 0; i < c.calls.size(); ++i)
    put(std::string("calls.command.") + kCommands[i].name, c.calls[i]);
}

std::string json_escape(std::string_view s) {
  std::string o;
  o.reserve(s.size() + 2);
  o += '"';
  for (char ch : s) {
    unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += ch;
    } else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += ch;
    }
  }
  o += '"';
  return o;
}

namespace {

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

// RFC 4180: fields with a comma, quote or line break are quoted, quotes doubled.
std::string csv_field(std::string_view s) {
  if (s.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(s);
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += '"';
    o += c;
  }
  return o + '"';
}

std::string join_peers(const std::vector<std::string>& peers) {
  std::string s;
  for (const std::string& p : peers) s += (s.empty() ? "" : " ") + p;
  return s;
}

}  // namespace

std::string format_json(const Row& r) {
  const Labels& l = *r.labels;
  std::string o = "{\"schema\":\"tessera-perf\",\"version\":" + std::to_string(kSchemaVersion);
  o += ",\"time\":" + number(r.time);
  o += ",\"host\":" + json_escape(l.host);
  o += ",\"pid\":" + std::to_string(l.pid);
  o += ",\"rank\":" + std::to_string(l.rank);
  o += ",\"side\":" + json_escape(l.side);
  o += ",\"server\":" + json_escape(l.server);
  o += ",\"token\":" + json_escape(l.token);
  o += ",\"instance\":" + std::to_string(l.instance);
  o += ",\"position\":" + std::to_string(l.position);
  o += ",\"peers\":[";
  for (std::size_t i = 0; i < r.peers.size(); ++i) o += (i ? "," : "") + json_escape(r.peers[i]);
  o += "],\"frame\":" + std::to_string(r.frame);
  o += ",\"trigger\":" + json_escape(r.trigger);
  o += ",\"counters\":{\"frames\":" + std::to_string(r.frames);
  o += ",\"interval_ns\":" + std::to_string(r.interval_ns);
  for (const auto& [name, value] : r.counters)
    o += "," + json_escape(name) + ":" + std::to_string(value);
  o += "}}\n";
  return o;
}

std::string csv_header() {
  return "version,time,host,pid,rank,side,server,token,instance,position,peers,frame,trigger,"
         "counter,value\n";
}

std::string format_csv(const Row& r) {
  const Labels& l = *r.labels;
  std::string head = std::to_string(kSchemaVersion) + "," + number(r.time) + "," +
                     csv_field(l.host) + "," + std::to_string(l.pid) + "," +
                     std::to_string(l.rank) + "," + csv_field(l.side) + "," + csv_field(l.server) +
                     "," + csv_field(l.token) + "," + std::to_string(l.instance) + "," +
                     std::to_string(l.position) + "," + csv_field(join_peers(r.peers)) + "," +
                     std::to_string(r.frame) + "," + csv_field(r.trigger) + ",";
  std::string o = head + "frames," + std::to_string(r.frames) + "\n";
  o += head + "interval_ns," + std::to_string(r.interval_ns) + "\n";
  for (const auto& [name, value] : r.counters)
    o += head + name + "," + std::to_string(value) + "\n";
  return o;
}

}  // namespace tessera::perf
