#include "strip.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <regex>
#include <string>

#include "tessera/dispatch/command_info.h"

namespace tessera::tilesort {

Stripper::Stripper() {
  // Classes follow from the command names, so every variant (glColor4ub, glNormal3sv, ...)
  // is covered without a list of them.
  struct Rule {
    std::regex pattern;
    Class cls;
    std::uint32_t group;
  };
  const std::vector<Rule> rules = {
      {std::regex("gl(Begin|End|Vertex[234][dfis]v?|EvalCoord[12][df]v?|EvalPoint[12]|"
                  "Rect[dfis]v?|DrawArrays.*|DrawElements.*|DrawRangeElements.*|"
                  "MultiDraw.*|crDrawElements(Offset|Data))"),
       kDrop, 0},
      {std::regex("glColor[34](b|d|f|i|s|ub|ui|us)v?"), kAttribute, 1},
      {std::regex("glSecondaryColor3(b|d|f|i|s|ub|ui|us)v?(EXT)?"), kAttribute, 2},
      {std::regex("glNormal3[bdfis]v?"), kAttribute, 3},
      {std::regex("glTexCoord[1-4][dfis]v?"), kAttribute, 4},
      {std::regex("glFogCoord[df]v?(EXT)?"), kAttribute, 5},
      {std::regex("glEdgeFlagv?"), kAttribute, 6},
      {std::regex("glIndex(d|f|i|s|ub)v?"), kAttribute, 7},
      {std::regex("glMultiTexCoord[1-4][dfis]v?(ARB)?"), kAttributeByIndex, 8},
      {std::regex("glVertexAttrib[1-4](N?(b|d|f|i|s|ub|ui|us)|Nub)v?(ARB)?"), kAttributeByIndex, 9},
  };
  for (std::size_t slot = 0; slot < kCommandCount; ++slot) {
    const CommandInfo& c = kCommands[slot];
    for (const Rule& r : rules) {
      if (std::regex_match(c.name, r.pattern)) {
        classes_[c.opcode] = Info{r.cls, r.group};
        break;
      }
    }
  }
  const std::regex allowed(
      "gl(Vertex[234][dfis]v?|Color[34](b|d|f|i|s|ub|ui|us)v?|"
      "SecondaryColor3(b|d|f|i|s|ub|ui|us)v?(EXT)?|Normal3[bdfis]v?|TexCoord[1-4][dfis]v?|"
      "MultiTexCoord[1-4][dfis]v?(ARB)?|FogCoord[df]v?(EXT)?|EdgeFlagv?|Index(d|f|i|s|ub)v?|"
      "VertexAttrib[1-4](N?(b|d|f|i|s|ub|ui|us)|Nub)v?(ARB)?|EvalCoord[12][df]v?|"
      "EvalPoint[12]|Material[fi]v?|CallLists?|ArrayElement(EXT)?)");
  for (std::size_t slot = 0; slot < kCommandCount; ++slot)
    if (std::regex_match(kCommands[slot].name, allowed))
      allowed_in_begin_.insert(kCommands[slot].opcode);
  begin_ = kCommands[find_command("glBegin")].opcode;
  end_ = kCommands[find_command("glEnd")].opcode;
  call_list_ = kCommands[find_command("glCallList")].opcode;
  classes_[call_list_] = Info{kCallList, 0};
}

std::vector<std::byte> Stripper::strip(std::span<const std::byte> in,
                                       unsigned int (*stripped_name)(unsigned int)) const {
  std::vector<std::byte> out;
  // The last command of each attribute (group, index), waiting to be written before the next
  // command that is kept: order among state changes is preserved, repeats are not.
  std::map<std::uint64_t, std::pair<std::size_t, std::size_t>> pending;  // key -> offset, len
  auto flush_pending = [&] {
    std::vector<std::pair<std::size_t, std::size_t>> runs;
    for (auto& [k, v] : pending) runs.push_back(v);
    std::sort(runs.begin(), runs.end());
    for (auto [at, len] : runs)
      out.insert(out.end(), in.begin() + long(at), in.begin() + long(at + len));
    pending.clear();
  };
  std::size_t at = 0;
  while (at + 8 <= in.size()) {
    std::uint32_t opcode, len;
    std::memcpy(&opcode, in.data() + at, 4);
    std::memcpy(&len, in.data() + at + 4, 4);
    if (len < 8 || at + len > in.size()) break;  // our own encoding: cannot happen
    auto it = classes_.find(opcode);
    Class cls = it == classes_.end() ? kKeep : it->second.cls;
    std::uint32_t group = it == classes_.end() ? 0 : it->second.group;
    switch (cls) {
      case kDrop:
        break;
      case kAttribute:
        pending[std::uint64_t(group) << 32] = {at, len};
        break;
      case kAttributeByIndex: {
        std::uint32_t index = 0;
        if (len >= 12) std::memcpy(&index, in.data() + at + 8, 4);
        // Generic attribute 0 is the vertex position itself.
        if (group == 9 && index == 0) break;
        pending[(std::uint64_t(group) << 32) | index] = {at, len};
        break;
      }
      case kCallList: {
        flush_pending();
        std::size_t start = out.size();
        out.insert(out.end(), in.begin() + long(at), in.begin() + long(at + len));
        if (len >= 12) {
          std::uint32_t list;
          std::memcpy(&list, out.data() + start + 8, 4);
          list = stripped_name(list);
          std::memcpy(out.data() + start + 8, &list, 4);
        }
        break;
      }
      case kKeep:
        flush_pending();
        out.insert(out.end(), in.begin() + long(at), in.begin() + long(at + len));
        break;
    }
    at += len;
  }
  flush_pending();
  return out;
}

bool Stripper::refused_inside_begin(std::span<const std::byte> in) const {
  bool inside = false;
  std::size_t at = 0;
  while (at + 8 <= in.size()) {
    std::uint32_t opcode, len;
    std::memcpy(&opcode, in.data() + at, 4);
    std::memcpy(&len, in.data() + at + 4, 4);
    if (len < 8 || at + len > in.size()) break;
    if (opcode == end_)
      inside = false;
    else if (inside && !allowed_in_begin_.count(opcode))
      return true;
    else if (opcode == begin_)
      inside = true;
    at += len;
  }
  return false;
}

}  // namespace tessera::tilesort
