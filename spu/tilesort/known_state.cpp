#include "known_state.h"

#include <algorithm>
#include <cstring>
#include <regex>

#include "tessera/command_list.h"

namespace tessera::tilesort {
namespace {

// glPushAttrib's groups that save enables (every cap is also in GL_ENABLE_BIT).
constexpr GLbitfield kCurrentBit = 0x1, kPointBit = 0x2, kLineBit = 0x4, kPolygonBit = 0x8,
                     kLightingBit = 0x40, kFogBit = 0x80, kDepthBit = 0x100, kStencilBit = 0x400,
                     kTransformBit = 0x1000, kEnableBit = 0x2000, kColorBit = 0x4000,
                     kEvalBit = 0x10000, kTextureBit = 0x40000, kScissorBit = 0x80000,
                     kMultisampleBit = 0x20000000;
constexpr GLbitfield kClientVertexArrayBit = 0x2;

struct Cap {
  GLenum cap;
  GLbitfield group;
  bool initial;
};

// The GL 1.x compatibility caps every implementation has (GL 1.4's minimum of 6 clip planes
// and 8 lights), with the attribute group that saves them besides GL_ENABLE_BIT.
constexpr Cap kCaps[] = {
    {0x0BC0, kColorBit, false},        // GL_ALPHA_TEST
    {0x0D80, kEvalBit, false},         // GL_AUTO_NORMAL
    {0x0BE2, kColorBit, false},        // GL_BLEND
    {0x3000, kTransformBit, false},    // GL_CLIP_PLANE0
    {0x3001, kTransformBit, false},    // GL_CLIP_PLANE1
    {0x3002, kTransformBit, false},    // GL_CLIP_PLANE2
    {0x3003, kTransformBit, false},    // GL_CLIP_PLANE3
    {0x3004, kTransformBit, false},    // GL_CLIP_PLANE4
    {0x3005, kTransformBit, false},    // GL_CLIP_PLANE5
    {0x0BF2, kColorBit, false},        // GL_COLOR_LOGIC_OP
    {0x0B57, kLightingBit, false},     // GL_COLOR_MATERIAL
    {0x8458, kFogBit, false},          // GL_COLOR_SUM
    {0x0B44, kPolygonBit, false},      // GL_CULL_FACE
    {0x0B71, kDepthBit, false},        // GL_DEPTH_TEST
    {0x0BD0, kColorBit, true},         // GL_DITHER
    {0x0B60, kFogBit, false},          // GL_FOG
    {0x0BF1, kColorBit, false},        // GL_INDEX_LOGIC_OP
    {0x4000, kLightingBit, false},     // GL_LIGHT0
    {0x4001, kLightingBit, false},     // GL_LIGHT1
    {0x4002, kLightingBit, false},     // GL_LIGHT2
    {0x4003, kLightingBit, false},     // GL_LIGHT3
    {0x4004, kLightingBit, false},     // GL_LIGHT4
    {0x4005, kLightingBit, false},     // GL_LIGHT5
    {0x4006, kLightingBit, false},     // GL_LIGHT6
    {0x4007, kLightingBit, false},     // GL_LIGHT7
    {0x0B50, kLightingBit, false},     // GL_LIGHTING
    {0x0B20, kLineBit, false},         // GL_LINE_SMOOTH
    {0x0B24, kLineBit, false},         // GL_LINE_STIPPLE
    {0x0D90, kEvalBit, false},         // GL_MAP1_COLOR_4
    {0x0D91, kEvalBit, false},         // GL_MAP1_INDEX
    {0x0D92, kEvalBit, false},         // GL_MAP1_NORMAL
    {0x0D93, kEvalBit, false},         // GL_MAP1_TEXTURE_COORD_1
    {0x0D94, kEvalBit, false},         // GL_MAP1_TEXTURE_COORD_2
    {0x0D95, kEvalBit, false},         // GL_MAP1_TEXTURE_COORD_3
    {0x0D96, kEvalBit, false},         // GL_MAP1_TEXTURE_COORD_4
    {0x0D97, kEvalBit, false},         // GL_MAP1_VERTEX_3
    {0x0D98, kEvalBit, false},         // GL_MAP1_VERTEX_4
    {0x0DB0, kEvalBit, false},         // GL_MAP2_COLOR_4
    {0x0DB1, kEvalBit, false},         // GL_MAP2_INDEX
    {0x0DB2, kEvalBit, false},         // GL_MAP2_NORMAL
    {0x0DB3, kEvalBit, false},         // GL_MAP2_TEXTURE_COORD_1
    {0x0DB4, kEvalBit, false},         // GL_MAP2_TEXTURE_COORD_2
    {0x0DB5, kEvalBit, false},         // GL_MAP2_TEXTURE_COORD_3
    {0x0DB6, kEvalBit, false},         // GL_MAP2_TEXTURE_COORD_4
    {0x0DB7, kEvalBit, false},         // GL_MAP2_VERTEX_3
    {0x0DB8, kEvalBit, false},         // GL_MAP2_VERTEX_4
    {0x809D, kMultisampleBit, true},   // GL_MULTISAMPLE
    {0x0BA1, kTransformBit, false},    // GL_NORMALIZE
    {0x0B10, kPointBit, false},        // GL_POINT_SMOOTH
    {0x8037, kPolygonBit, false},      // GL_POLYGON_OFFSET_FILL
    {0x2A02, kPolygonBit, false},      // GL_POLYGON_OFFSET_LINE
    {0x2A01, kPolygonBit, false},      // GL_POLYGON_OFFSET_POINT
    {0x0B41, kPolygonBit, false},      // GL_POLYGON_SMOOTH
    {0x0B42, kPolygonBit, false},      // GL_POLYGON_STIPPLE
    {0x803A, kTransformBit, false},    // GL_RESCALE_NORMAL
    {0x809E, kMultisampleBit, false},  // GL_SAMPLE_ALPHA_TO_COVERAGE
    {0x809F, kMultisampleBit, false},  // GL_SAMPLE_ALPHA_TO_ONE
    {0x80A0, kMultisampleBit, false},  // GL_SAMPLE_COVERAGE
    {0x0C11, kScissorBit, false},      // GL_SCISSOR_TEST
    {0x0B90, kStencilBit, false},      // GL_STENCIL_TEST
};
static_assert(std::size(kCaps) <= 64);

// Per texture unit (the active one), saved by GL_TEXTURE_BIT for every unit.
constexpr GLenum kUnitCapList[] = {
    0x0DE0,  // GL_TEXTURE_1D
    0x0DE1,  // GL_TEXTURE_2D
    0x806F,  // GL_TEXTURE_3D
    0x8513,  // GL_TEXTURE_CUBE_MAP
    0x0C60,  // GL_TEXTURE_GEN_S
    0x0C61,  // GL_TEXTURE_GEN_T
    0x0C62,  // GL_TEXTURE_GEN_R
    0x0C63,  // GL_TEXTURE_GEN_Q
};

constexpr GLenum kTextureCoordArray = 0x8078;
constexpr GLenum kClientCapList[] = {
    0x8074,  // GL_VERTEX_ARRAY
    0x8075,  // GL_NORMAL_ARRAY
    0x8076,  // GL_COLOR_ARRAY
    0x8077,  // GL_INDEX_ARRAY
    0x8079,  // GL_EDGE_FLAG_ARRAY
    0x8457,  // GL_FOG_COORD_ARRAY
    0x845E,  // GL_SECONDARY_COLOR_ARRAY
};

template <class List>
int index_of(const List& list, GLenum cap) {
  for (std::size_t i = 0; i < std::size(list); ++i)
    if (list[i] == cap) return int(i);
  return -1;
}

int cap_index(GLenum cap) {
  for (std::size_t i = 0; i < std::size(kCaps); ++i)
    if (kCaps[i].cap == cap) return int(i);
  return -1;
}

std::optional<bool> tri(std::int8_t v) {
  if (v < 0) return std::nullopt;
  return v != 0;
}

}  // namespace

KnownState::KnownState() {
  caps_.fill(-1);
  for (std::size_t i = 0; i < std::size(kCaps); ++i) caps_[i] = kCaps[i].initial ? 1 : 0;
  for (auto& u : unit_caps_) u.fill(0);
  client_.fill(0);
  client_texcoord_.fill(0);
  texcoord_known_.fill(true);
  for (auto& t : texcoord_) t = {0, 0, 0, 1};
}

bool KnownState::followed(GLenum cap) {
  return cap_index(cap) >= 0 || per_unit(cap);
}

bool KnownState::per_unit(GLenum cap) {
  return index_of(kUnitCapList, cap) >= 0;
}

void KnownState::enable(GLenum cap, bool on, unsigned unit) {
  if (int i = cap_index(cap); i >= 0) {
    caps_[std::size_t(i)] = on ? 1 : 0;
    return;
  }
  int u = index_of(kUnitCapList, cap);
  if (u < 0) return;
  // A unit beyond those followed: which unit GL changes (if any) is not decided here.
  if (unit >= unsigned(kUnits)) return forget_cap(cap);
  unit_caps_[unit][std::size_t(u)] = on ? 1 : 0;
}

void KnownState::forget_cap(GLenum cap) {
  if (int i = cap_index(cap); i >= 0) caps_[std::size_t(i)] = -1;
  if (int u = index_of(kUnitCapList, cap); u >= 0)
    for (auto& unit : unit_caps_) unit[std::size_t(u)] = -1;
}

void KnownState::forget_enables() {
  caps_.fill(-1);
  for (auto& u : unit_caps_) u.fill(-1);
}

std::optional<bool> KnownState::enabled(GLenum cap, unsigned unit) const {
  if (int i = cap_index(cap); i >= 0) return tri(caps_[std::size_t(i)]);
  int u = index_of(kUnitCapList, cap);
  if (u < 0 || unit >= unsigned(kUnits)) return std::nullopt;
  return tri(unit_caps_[unit][std::size_t(u)]);
}

bool KnownState::client_cap(GLenum cap) {
  return cap == kTextureCoordArray || index_of(kClientCapList, cap) >= 0;
}

void KnownState::client_enable(GLenum cap, bool on) {
  if (cap == kTextureCoordArray) {
    if (client_active_ >= unsigned(kUnits)) {
      client_texcoord_.fill(-1);
      return;
    }
    client_texcoord_[client_active_] = on ? 1 : 0;
    return;
  }
  if (int i = index_of(kClientCapList, cap); i >= 0) client_[std::size_t(i)] = on ? 1 : 0;
}

void KnownState::forget_client() {
  client_.fill(-1);
  client_texcoord_.fill(-1);
}

std::optional<bool> KnownState::client_enabled(GLenum cap) const {
  if (cap == kTextureCoordArray) {
    if (client_active_ >= unsigned(kUnits)) return std::nullopt;
    return tri(client_texcoord_[client_active_]);
  }
  int i = index_of(kClientCapList, cap);
  if (i < 0) return std::nullopt;
  return tri(client_[std::size_t(i)]);
}

void KnownState::set_color(const float v[4]) {
  std::memcpy(color_, v, sizeof color_);
  color_known_ = true;
}

void KnownState::set_normal(const float v[3]) {
  std::memcpy(normal_, v, sizeof normal_);
  normal_known_ = true;
}

void KnownState::set_texcoord(unsigned unit, const float v[4]) {
  if (unit >= unsigned(kUnits)) return forget_texcoords();
  std::memcpy(texcoord_[unit].data(), v, sizeof(float) * 4);
  texcoord_known_[unit] = true;
}

void KnownState::forget_texcoords() {
  texcoord_known_.fill(false);
}

void KnownState::forget_current() {
  color_known_ = normal_known_ = false;
  forget_texcoords();
}

bool KnownState::current(GLenum pname, unsigned unit, float out[4], int* n) const {
  switch (pname) {
    case 0x0B00:  // GL_CURRENT_COLOR
      if (!color_known_) return false;
      std::memcpy(out, color_, sizeof color_);
      *n = 4;
      return true;
    case 0x0B02:  // GL_CURRENT_NORMAL
      if (!normal_known_) return false;
      std::memcpy(out, normal_, sizeof normal_);
      *n = 3;
      return true;
    case 0x0B03:  // GL_CURRENT_TEXTURE_COORDS, of the active texture unit
      if (unit >= unsigned(kUnits) || !texcoord_known_[unit]) return false;
      std::memcpy(out, texcoord_[unit].data(), sizeof(float) * 4);
      *n = 4;
      return true;
  }
  return false;
}

void KnownState::restore(const KnownState& saved, GLbitfield mask) {
  for (std::size_t i = 0; i < std::size(kCaps); ++i)
    if (mask & (kEnableBit | kCaps[i].group)) caps_[i] = saved.caps_[i];
  if (mask & (kEnableBit | kTextureBit)) unit_caps_ = saved.unit_caps_;
  if (mask & kCurrentBit) {
    color_known_ = saved.color_known_;
    normal_known_ = saved.normal_known_;
    std::memcpy(color_, saved.color_, sizeof color_);
    std::memcpy(normal_, saved.normal_, sizeof normal_);
    texcoord_known_ = saved.texcoord_known_;
    texcoord_ = saved.texcoord_;
  }
}

void KnownState::restore_client(const KnownState& saved, GLbitfield mask) {
  if (!(mask & kClientVertexArrayBit)) return;
  client_ = saved.client_;
  client_texcoord_ = saved.client_texcoord_;
  client_active_ = saved.client_active_;
}

// ---- ForgetWrapper ----
namespace {

template <class S>
struct ForgetThunk;

template <class R, class... A>
struct ForgetThunk<Slot<R, A...>> {
  static R call(void* self, A... a) {
    auto* e = static_cast<ForgetWrapper::Entry*>(self);
    Slot<R, A...> inner{reinterpret_cast<typename Slot<R, A...>::Fn>(e->inner.fn), e->inner.self};
    if constexpr (std::is_void_v<R>) {
      inner(a...);
      e->target->forget(e->what);
    } else {
      R r = inner(a...);
      e->target->forget(e->what);
      return r;
    }
  }
};

}  // namespace

void ForgetWrapper::wrap(DispatchTable& table, Target* target) {
  // Classes follow from the names, as in strip.cpp, so that every variant (half floats,
  // packed types, fixed point, the SUN vertex combinations, indirect and multi draws) is
  // caught without a list. A draw from arrays leaves current values undefined (GL 2.1
  // section 2.8), and evaluators are not decoded here.
  struct Rule {
    std::regex pattern;
    StateOp::Kind what;
  };
  const std::vector<Rule> rules = {
      {std::regex("gl(Color[34]|ColorP[34]|Normal3|NormalP3|NormalStream3|TexCoord[1-4]|"
                  "TexCoordP[1-4]|MultiTexCoord[1-4]|MultiTexCoordP[1-4])[a-zA-Z0-9]*|"
                  "gl(Color|Normal|TexCoord)[0-9][a-z]+(Color|Normal|Vertex)[a-zA-Z0-9]*SUN|"
                  "gl(DrawArrays|DrawElements|DrawRangeElements|MultiDraw|DrawTransformFeedback|"
                  "ArrayElement|DrawElementArray|DrawRangeElementArray|MultiDrawElementArray|"
                  "MultiDrawRangeElementArray|MultiModeDraw|EvalCoord|EvalPoint|EvalMesh|"
                  "DrawCommands|DrawMesh)[a-zA-Z0-9]*"),
       StateOp::kForgetCurrent},
      {std::regex("gl(Enable|Disable)(i|Indexed)[A-Z]*|"
                  "gl(Enable|Disable)[A-Za-z]*(EXT|NV|OES|APPLE|QCOM)"),
       StateOp::kForgetEnables},
      // Placed through the viewport, so at the tile offsets in force when it runs.
      {std::regex("glRasterPos[234][a-z]+"), StateOp::kRasterPlaced},
  };
  for (std::size_t slot = 0; slot < kCommandCount; ++slot) {
    const CommandInfo& c = kCommands[slot];
    for (const Rule& r : rules) {
      if (!std::regex_match(c.name, r.pattern)) continue;
      Entry& e = entries_[slot];
      e = Entry{target, r.what, raw_slots(table)[slot]};
      break;
    }
  }
#define TESSERA_WRAP_FORGET(i, name)                          \
  if (entries_[i].target) {                                   \
    table.name.fn = &ForgetThunk<decltype(table.name)>::call; \
    table.name.self = &entries_[i];                           \
  }
  TESSERA_COMMANDS(TESSERA_WRAP_FORGET)
#undef TESSERA_WRAP_FORGET
}

}  // namespace tessera::tilesort
