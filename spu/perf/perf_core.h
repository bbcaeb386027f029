#pragma once

// The parts of the perf SPU that do not depend on a chain: which category a command is in,
// how many primitives a count of vertices makes, the counters of one interval, and the
// output rows (docs/perf.md is the schema; keep the two together).

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tessera/dispatch/command_info.h"
#include "tessera/spu/spu.h"

namespace tessera::perf {

inline constexpr int kSchemaVersion = 1;

enum Category : std::uint8_t {
  kGeometry,
  kState,
  kTexture,
  kDisplayList,
  kBuffer,
  kQuery,
  kSync,
  kWindow,
  kCategoryCount
};
const char* category_name(int category);
// The rule of docs/perf.md, "Categories": from the command's name, its GLX flag and its
// registry category (Tessera's CR_window_system), first match wins.
Category category_of(std::string_view name, std::uint32_t flags, std::string_view registry);

// How a command takes part in immediate mode.
enum class VertexRole : std::uint8_t {
  kNone,
  kVertex,  // glVertex*, glArrayElement: one vertex
  kAttrib,  // glVertexAttrib*: one vertex when its index is 0 (as in the compatibility profile)
};
VertexRole vertex_role(std::string_view name);

// How vertices reached GL. kList is what glCallList(s) replayed (as recorded when the list
// was compiled); kCompiled is what went into a list under GL_COMPILE and was not drawn.
enum DrawKind { kImmediate, kArrays, kIndexed, kInstanced, kList, kCompiled, kDrawKindCount };
const char* draw_kind_name(int kind);

// Primitive modes GL_POINTS (0) to GL_PATCHES (14); 15 collects anything else.
inline constexpr int kModeCount = 16;
int mode_index(GLenum mode);
const char* mode_name(int index);
// Primitives `vertices` make in `mode` (patches and unknown modes: 0, their size is state).
std::uint64_t primitives(GLenum mode, std::uint64_t vertices);

enum Timer {
  kTimeSwap,
  kTimeFinish,
  kTimeFlush,
  kTimeBarrier,
  kTimeSemaphore,
  kTimeSync,
  kTimerCount,
  kNoTimer = 255
};
const char* timer_name(int timer);

enum TextureOp { kImage, kSubImage };

struct DrawCounts {
  std::uint64_t vertices[kDrawKindCount][kModeCount] = {};
  std::uint64_t primitives[kDrawKindCount][kModeCount] = {};
  void add(const DrawCounts& o);
};

// Everything perf counts over one interval (between two dumps), or in total.
struct Counters {
  std::vector<std::uint64_t> calls = std::vector<std::uint64_t>(kCommandCount, 0);
  DrawCounts draws;
  std::uint64_t texture_bytes[2][3] = {};  // [TextureOp][dimensions - 1]
  std::uint64_t lists_defined = 0, lists_called = 0;
  std::uint64_t buffer_data = 0, buffer_subdata = 0, buffer_allocated = 0;
  std::uint64_t pixels_draw = 0, pixels_read = 0;
  std::uint64_t frames = 0;
  std::uint64_t time_ns[kTimerCount] = {};
  void add(const Counters& o);
  void clear();
};

using CounterList = std::vector<std::pair<std::string, std::uint64_t>>;

// The named counters of `c` in the schema's order, nonzero ones only (frames and
// interval_ns are added by the row). `categories` is the category of every slot. `net` is
// one entry per connection, already the difference over the interval; `server_side` says
// which direction a round trip's answer goes.
void flatten(const Counters& c, const std::vector<Category>& categories,
             const std::vector<ConnectionCounters>& net, bool server_side, CounterList* out);

// net: `now - before`, connection by connection (a connection `before` lacks counts from 0).
std::vector<ConnectionCounters> difference(const std::vector<ConnectionCounters>& now,
                                           const std::vector<ConnectionCounters>& before);

// What every row of one SPU instance carries.
struct Labels {
  std::string host;
  long pid = 0;
  long rank = 0;
  std::string side;    // app | server
  std::string server;  // the `server` option, or the default for the side
  std::string token;
  int instance = 0;
  int position = 0;
};

struct Row {
  const Labels* labels = nullptr;
  std::vector<std::string> peers;
  double time = 0;  // seconds since the epoch
  std::uint64_t frame = 0;
  std::string trigger;  // swap finish flush request exit
  std::uint64_t frames = 0;
  std::uint64_t interval_ns = 0;
  CounterList counters;
};

std::string format_json(const Row& row);
std::string csv_header();
std::string format_csv(const Row& row);

std::string json_escape(std::string_view s);

}  // namespace tessera::perf
