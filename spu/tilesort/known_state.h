#pragma once

// State the program sets that tilesort answers queries from without a round trip: the
// server-side enables (glIsEnabled and glGet* of a cap), the client-state enables, and the
// current colour, normal and texture coordinates. Each value is known or not. What cannot be
// known for sure here (what a vertex-array draw leaves as current values, a cap changed by
// an indexed or direct-state-access command, an attribute stack that may have overflowed on
// the server, glCallLists of lists that change state) is forgotten, and asked of server 0.
//
// Display lists: what a list does to this state is recorded as StateOps while it is
// compiled and replayed when it is called, in order with its matrix operations.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "tessera/dispatch/command_info.h"

namespace tessera::tilesort {

// One change of followed state, as recorded in a display list (or applied at once).
struct StateOp {
  enum Kind : std::uint8_t {
    kEnable,         // a = cap, b = 1 on / 0 off
    kForgetCap,      // a = cap (glEnablei and the like)
    kForgetEnables,  // every server-side enable
    kForgetCurrent,  // every current value (arrays, evaluators, commands not decoded here)
    kActiveTexture,  // a = GL_TEXTUREi
    kBindTexture,    // a = target, b = name
    kPushAttrib,     // a = mask
    kPopAttrib,
    kColor,           // v
    kNormal,          // v[0..2]
    kTexCoord,        // a = unit index, v
    kForgetTexCoord,  // a texture coordinate of a unit not followed: all of them
    kListBase,        // a = glListBase's base
    kForgetAll,       // what glCallLists of unknown lists may change: all of the above
    kRasterPlaced,    // glRasterPos*: the servers' raster positions are at the tiles' offsets
  } kind;
  unsigned int a = 0, b = 0;
  float v[4] = {0, 0, 0, 1};
};

class KnownState {
 public:
  static constexpr int kUnits = 8;  // texture units followed (Mesa's fixed-function units)

  KnownState();  // GL's initial state

  // Server-side caps; `unit` is the active texture unit's index (for the per-unit caps).
  static bool followed(GLenum cap);
  static bool per_unit(GLenum cap);
  void enable(GLenum cap, bool on, unsigned unit);
  void forget_cap(GLenum cap);
  void forget_enables();
  std::optional<bool> enabled(GLenum cap, unsigned unit) const;

  // Client state (glEnableClientState); texture coordinate arrays are per client unit.
  static bool client_cap(GLenum cap);
  void client_enable(GLenum cap, bool on);
  void set_client_active(unsigned unit) { client_active_ = unit; }
  unsigned client_active() const { return client_active_; }
  void forget_client();
  std::optional<bool> client_enabled(GLenum cap) const;

  // Current values. `n`: how many components the query returns.
  void set_color(const float v[4]);
  void set_normal(const float v[3]);
  void set_texcoord(unsigned unit, const float v[4]);
  void forget_texcoords();
  void forget_current();
  bool current(GLenum pname, unsigned unit, float out[4], int* n) const;

  // glPopAttrib / glPopClientAttrib: what `mask` saved in `saved` comes back.
  void restore(const KnownState& saved, GLbitfield mask);
  void restore_client(const KnownState& saved, GLbitfield mask);

 private:
  static constexpr int kGlobalCaps = 64, kUnitCaps = 8, kClientCaps = 8;
  std::array<std::int8_t, kGlobalCaps> caps_{};  // -1 unknown, 0, 1
  std::array<std::array<std::int8_t, kUnitCaps>, kUnits> unit_caps_{};
  std::array<std::int8_t, kClientCaps> client_{};
  std::array<std::int8_t, kUnits> client_texcoord_{};
  unsigned client_active_ = 0;
  bool color_known_ = true, normal_known_ = true;
  float color_[4] = {1, 1, 1, 1}, normal_[3] = {0, 0, 1};
  std::array<bool, kUnits> texcoord_known_{};
  std::array<std::array<float, 4>, kUnits> texcoord_{};
};

// Wraps every slot whose command sets current values or enables in a way this SPU does not
// decode (glColor4hNV, glColorP3ui, glDrawArraysIndirect, glEnableIndexedEXT, ...), so that
// the value is forgotten after the call. Slots that are decoded exactly are installed over
// these afterwards.
class ForgetWrapper {
 public:
  struct Target {
    virtual ~Target() = default;
    virtual void forget(StateOp::Kind what) = 0;
  };
  void wrap(DispatchTable& table, Target* target);

  struct Entry {
    Target* target;
    StateOp::Kind what;
    RawSlot inner;
  };

 private:
  std::array<Entry, kCommandCount> entries_{};
};

}  // namespace tessera::tilesort
