#include "retained.h"

#include <algorithm>

namespace tessera::tilesort {

Change& Retained::add(std::uint64_t s, std::int64_t key, bool full) {
  if (full) {
    if (key == kAllKeys) {
      changes.clear();
    } else {
      changes.erase(std::remove_if(changes.begin(), changes.end(),
                                   [&](const Change& c) { return c.key == key; }),
                    changes.end());
    }
  }
  seq = s;
  changes.push_back(Change{s, key, {}});
  return changes.back();
}

}  // namespace tessera::tilesort
