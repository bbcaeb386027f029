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
#include <vector>

namespace tessera::tilesort {

class Stripper {
 public:
  Stripper();
  // `stripped_name(list)` is the name of a list's stripped form on the servers.
  std::vector<std::byte> strip(std::span<const std::byte> commands,
                               unsigned int (*stripped_name)(unsigned int list)) const;
  std::uint32_t call_list_opcode() const { return call_list_; }

 private:
  enum Class : std::uint8_t { kKeep, kDrop, kAttribute, kAttributeByIndex, kCallList };
  struct Info {
    Class cls = kKeep;
    std::uint32_t group = 0;  // attributes that set the same current value share a group
  };
  std::unordered_map<std::uint32_t, Info> classes_;
  std::uint32_t call_list_ = 0;
};

}  // namespace tessera::tilesort
