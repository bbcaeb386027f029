#include "begin_end.h"

#include <regex>
#include <string_view>
#include <vector>

#include "tessera/command_list.h"

namespace tessera::pack {

namespace {

constexpr GLenum kINVALID_OPERATION = 0x0502, kCOMPILE = 0x1300;

template <class S>
struct Thunk;

template <class R, class... A>
struct Thunk<Slot<R, A...>> {
  static R call(void* self, A... a) {
    auto* e = static_cast<BeginEndGuard::Entry*>(self);
    if (e->guard->refuse(*e)) return R();
    Slot<R, A...> inner{reinterpret_cast<typename Slot<R, A...>::Fn>(e->inner.fn), e->inner.self};
    return inner(a...);
  }
};

enum class Rule : std::uint8_t { kPass, kGuard, kClientSide };

// Per slot, from the command names (every variant of a vertex command is covered without a
// list of them): allowed inside glBegin/glEnd, refused, or refused and kept on the client.
const std::vector<Rule>& rules() {
  static const std::vector<Rule> r = [] {
    const std::regex allowed(
        "gl(Vertex|Color|SecondaryColor|Normal|TexCoord|MultiTexCoord|FogCoord|EdgeFlag|Index|"
        "EvalCoord|EvalPoint|Material|ArrayElement|CallList).*");
    const std::regex not_attribute(
        ".*(Pointer|Format|Binding|Divisor|Mask|Table|Func|FragmentOp|Blend|ArrayObject|"
        "Parameter).*|glColorMaterial|glIndexMaterialEXT|glVertexArray.*");
    const std::regex client_side(
        "gl(.*Pointer(EXT|ARB)?|InterleavedArrays|(Enable|Disable)ClientState|"
        "ClientActiveTexture(ARB)?|(Push|Pop)ClientAttrib|PixelStore[fi]|Gen(Lists|Textures|"
        "Buffers(ARB)?)|GetString|GetPointerv|GetError|FeedbackBuffer|SelectBuffer)");
    std::vector<Rule> out(kCommandCount, Rule::kGuard);
    constexpr std::uint32_t kNotGL = CommandInfo::kGlx | CommandInfo::kWindowSystem;
    for (std::size_t i = 0; i < kCommandCount; ++i) {
      std::string_view name = kCommands[i].name;
      const std::string n(name);
      if ((kCommands[i].flags & kNotGL) || !name.starts_with("gl") || n == "glBegin" ||
          n == "glEnd" || n == "glNewList" || n == "glEndList" ||
          (std::regex_match(n, allowed) && !std::regex_match(n, not_attribute)))
        out[i] = Rule::kPass;
      else if (std::regex_match(n, client_side))
        out[i] = Rule::kClientSide;
    }
    return out;
  }();
  return r;
}

BeginEndGuard* self(void* s) {
  return static_cast<BeginEndGuard*>(s);
}

}  // namespace

bool BeginEndGuard::refuse(const Entry& e) {
  if (!inside_ || (compiling_ && !e.client_side)) return false;
  if (errors_) errors_->raise(kINVALID_OPERATION);
  return true;
}

void BeginEndGuard::install(DispatchTable& table, Refuser* errors) {
  errors_ = errors;
  const std::vector<Rule>& r = rules();
#define TESSERA_GUARD_SLOT(i, name)                     \
  if (r[i] != Rule::kPass) {                            \
    Entry& e = entries_[i];                             \
    e.guard = this;                                     \
    e.client_side = r[i] == Rule::kClientSide;          \
    e.inner = raw_slots(table)[i];                      \
    table.name.fn = &Thunk<decltype(table.name)>::call; \
    table.name.self = &e;                               \
  }
  TESSERA_COMMANDS(TESSERA_GUARD_SLOT)
#undef TESSERA_GUARD_SLOT
  next_ = table;
  // Begin/End and lists, followed: a glBegin compiled into a list (GL_COMPILE) does not run.
  // Inside an executing glBegin, glBegin, glNewList and glEndList are refused like the rest.
  static const Entry kList{nullptr, false, {}};
  table.glBegin = {[](void* s, GLenum mode) {
                     BeginEndGuard* g = self(s);
                     if (g->refuse(kList)) return;
                     if (g->compiling_ != kCOMPILE) g->inside_ = true;
                     g->next_.glBegin(mode);
                   },
                   this};
  table.glEnd = {[](void* s) {
                   BeginEndGuard* g = self(s);
                   if (g->compiling_ != kCOMPILE) g->inside_ = false;
                   g->next_.glEnd();
                 },
                 this};
  // A list may hold glBegin or glEnd: after one runs inside a primitive, whether the
  // primitive goes on is not known here, and the servers judge what follows.
  table.glCallList = {[](void* s, GLuint list) {
                        BeginEndGuard* g = self(s);
                        g->next_.glCallList(list);
                        if (!g->compiling_) g->inside_ = false;
                      },
                      this};
  table.glCallLists = {[](void* s, GLsizei n, GLenum type, const void* lists) {
                         BeginEndGuard* g = self(s);
                         g->next_.glCallLists(n, type, lists);
                         if (!g->compiling_) g->inside_ = false;
                       },
                       this};
  table.glNewList = {[](void* s, GLuint list, GLenum mode) {
                       BeginEndGuard* g = self(s);
                       if (g->refuse(kList)) return;
                       if (!g->inside_ && !g->compiling_) g->compiling_ = mode;
                       g->next_.glNewList(list, mode);
                     },
                     this};
  table.glEndList = {[](void* s) {
                       BeginEndGuard* g = self(s);
                       if (g->refuse(kList)) return;
                       if (!g->inside_) g->compiling_ = 0;
                       g->next_.glEndList();
                     },
                     this};
}

}  // namespace tessera::pack
