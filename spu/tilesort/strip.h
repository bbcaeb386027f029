#pragma once

// Geometry that misses a server's tiles is not sent there, but what it leaves behind is:
// the current colour, normal, texture coordinates and so on that the last vertex set stay
// set after glEnd, and a display list's state changes (materials, enables) stay changed
// after glCallList. The stripped form of encoded commands keeps exactly that: vertices,
// Begin and End are dropped, and of each run of current-attribute commands only the last
// per attribute is kept. Calls of lists become calls of their stripped forms.

#include <cstdint>
#include <span>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace tessera::tilesort {

class Stripper {
 public:
  Stripper();
  // `stripped_name(list)` is the name of a list's stripped form on the servers.
  std::vector<std::byte> strip(std::span<const std::byte> commands,
                               unsigned int (*stripped_name)(unsigned int list)) const;
  std::uint32_t call_list_opcode() const { return call_list_; }
  // Whether encoded commands hold, between a glBegin and its glEnd, a command GL refuses
  // there (GL 1.0, 2.6.3): GL raises GL_INVALID_OPERATION and ignores it, which a stripped
  // form (no glBegin) would not.
  bool refused_inside_begin(std::span<const std::byte> commands) const;

 private:
  enum Class : std::uint8_t { kKeep, kDrop, kAttribute, kAttributeByIndex, kCallList };
  struct Info {
    Class cls = kKeep;
    std::uint32_t group = 0;  // attributes that set the same current value share a group
  };
  std::unordered_map<std::uint32_t, Info> classes_;
  std::unordered_set<std::uint32_t> allowed_in_begin_;
  std::uint32_t begin_ = 0, end_ = 0;
  std::uint32_t call_list_ = 0;
};

}  // namespace tessera::tilesort
