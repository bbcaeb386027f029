// The generated command table against the Khronos registry itself, read here with plain
// string scanning so that the check does not share code with the generator.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "tessera/dispatch/command_info.h"
#include "tessera/dispatch/tables.h"

namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string strip_tags(std::string s) {
  s = std::regex_replace(s, std::regex("<[^>]*>"), "");
  s = std::regex_replace(s, std::regex("\\s+"), " ");
  s = std::regex_replace(s, std::regex("\\s*\\*\\s*"), " *");
  return s;
}

// The C prototype of `name` as the registry spells it: "void glFoo(GLenum mode, ...)".
std::string registry_prototype(const std::string& xml, const std::string& name) {
  size_t at = xml.find("<name>" + name + "</name></proto>");
  if (at == std::string::npos) return {};
  size_t begin = xml.rfind("<command", at);
  size_t end = xml.find("</command>", at);
  std::string block = xml.substr(begin, end - begin);
  std::smatch m;
  std::regex_search(block, m, std::regex("<proto[^>]*>(.*?)</proto>"));
  std::string proto = strip_tags(m[1]);
  std::vector<std::string> params;
  std::regex param_re("<param[^>]*>(.*?)</param>");
  for (auto it = std::sregex_iterator(block.begin(), block.end(), param_re);
       it != std::sregex_iterator(); ++it)
    params.push_back(strip_tags((*it)[1]));
  std::string out = proto + "(";
  for (size_t i = 0; i < params.size(); ++i) out += (i ? ", " : "") + params[i];
  return out + (params.empty() ? "void)" : ")");
}

std::string our_prototype(int slot) {
  const tessera::CommandInfo& c = tessera::kCommands[slot];
  std::string ret = c.ret;
  std::string out = ret + (ret.back() == '*' ? "" : " ") + c.name + "(" + c.params + ")";
  return strip_tags(out);
}

std::set<std::string> commands_of_block(const std::string& xml, const std::string& open_re) {
  std::set<std::string> names;
  // The block's end is found by text, not by a lazy `[\s\S]*?`: libstdc++'s regex recurses
  // once a character, which overflows the stack over a block of the registry under ASan.
  std::regex open(open_re);
  std::regex cmd_re("<command name=\"(\\w+)\"");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), open); it != std::sregex_iterator();
       ++it) {
    const std::size_t from = static_cast<std::size_t>(it->position(0) + it->length(0));
    const std::size_t to = std::min(xml.find("</feature>", from), xml.find("</extension>", from));
    const std::string body =
        xml.substr(from, to == std::string::npos ? std::string::npos : to - from);
    for (auto c = std::sregex_iterator(body.begin(), body.end(), cmd_re);
         c != std::sregex_iterator(); ++c)
      names.insert((*c)[1]);
  }
  return names;
}

const std::string& gl_xml() {
  static const std::string s = slurp(TESSERA_GL_XML);
  return s;
}

TEST(Registry, CommandCountMatchesRegistryAndOverlay) {
  std::string glx = slurp(TESSERA_GLX_XML);
  auto count = [](const std::string& xml) {
    size_t n = 0;
    for (size_t at = xml.find("</proto>"); at != std::string::npos;
         at = xml.find("</proto>", at + 1))
      ++n;
    return n;
  };
  // gl.xml and glx.xml, less the 3 SGI-header commands the overlay skips, plus the overlay's
  // 11 GL_CR_*, 5 glvnd-only GLX and 29 cr* wire-level commands.
  EXPECT_EQ(tessera::kCommandCount, count(gl_xml()) + count(glx) - 3 + 11 + 5 + 29);
}

TEST(Registry, EveryGlVersionCommandHasASlot) {
  std::set<std::string> need =
      commands_of_block(gl_xml(), "<feature api=\"gl\" name=\"GL_VERSION_[1-4]_[0-9]\"[^>]*>");
  EXPECT_GT(need.size(), 1000u);
  for (const std::string& n : need) EXPECT_GE(tessera::find_command(n), 0) << n;
}

TEST(Registry, MesaExtensionCommandsHaveSlots) {
  for (const char* ext : {"GL_ARB_vertex_buffer_object", "GL_EXT_framebuffer_object",
                          "GL_ARB_shader_objects", "GL_ARB_direct_state_access", "GL_KHR_debug",
                          "GL_ARB_bindless_texture", "GL_EXT_direct_state_access"}) {
    std::set<std::string> need =
        commands_of_block(gl_xml(), std::string("<extension name=\"") + ext + "\"[^>]*>");
    EXPECT_FALSE(need.empty()) << ext;
    for (const std::string& n : need) EXPECT_GE(tessera::find_command(n), 0) << ext << ": " << n;
  }
}

TEST(Registry, SampleSignaturesMatch) {
  for (const char* name :
       {"glBegin", "glVertex3f", "glTexImage2D", "glTexImage3D", "glGetString", "glShaderSource",
        "glMultiDrawElements", "glMapBufferRange", "glDebugMessageCallback", "glGetIntegerv",
        "glClientWaitSync", "glVertexAttribPointer", "glDrawElementsInstancedBaseVertex"}) {
    int slot = tessera::find_command(name);
    ASSERT_GE(slot, 0) << name;
    EXPECT_EQ(our_prototype(slot), registry_prototype(gl_xml(), name));
  }
  std::string glx = slurp(TESSERA_GLX_XML);
  for (const char* name : {"glXCreateContextAttribsARB", "glXChooseFBConfig",
                           "glXMakeContextCurrent", "glXSwapBuffers", "glXSwapIntervalEXT"}) {
    int slot = tessera::find_command(name);
    ASSERT_GE(slot, 0) << name;
    EXPECT_EQ(our_prototype(slot), registry_prototype(glx, name));
  }
}

TEST(Registry, OpcodesAreStableAndUnique) {
  std::set<std::uint32_t> seen;
  for (size_t i = 0; i < tessera::kCommandCount; ++i) {
    EXPECT_TRUE(seen.insert(tessera::kCommands[i].opcode).second) << tessera::kCommands[i].name;
    EXPECT_EQ(tessera::find_opcode(tessera::kCommands[i].opcode), static_cast<int>(i));
  }
  // The first numbers of the committed table; they must never change.
  EXPECT_EQ(tessera::kCommands[tessera::find_command("glAccum")].opcode, 1u);
  EXPECT_EQ(tessera::kCommands[tessera::find_command("glBegin")].opcode, 3u);
}

TEST(Registry, SyncIsDecidedFromTheSignature) {
  auto flags = [](const char* n) { return tessera::kCommands[tessera::find_command(n)].flags; };
  EXPECT_FALSE(flags("glVertex3f") & tessera::CommandInfo::kSync);
  EXPECT_FALSE(flags("glTexImage2D") & tessera::CommandInfo::kSync);
  EXPECT_TRUE(flags("glGetIntegerv") & tessera::CommandInfo::kSync);
  EXPECT_TRUE(flags("glGetError") & tessera::CommandInfo::kSync);
  EXPECT_TRUE(flags("glFinish") & tessera::CommandInfo::kSync);
  EXPECT_TRUE(flags("glXMakeCurrent") & tessera::CommandInfo::kGlx);
}

TEST(Registry, UnknownNamesAreNotFound) {
  EXPECT_EQ(tessera::find_command("glNoSuchThing"), -1);
  EXPECT_EQ(tessera::find_command(""), -1);
}

}  // namespace

TEST(Registry, AbiAliasesComeFromTheRegistryAndPassTheSameWay) {
  auto alias_of = [](const char* name) -> std::string {
    int slot = tessera::find_command(name);
    EXPECT_GE(slot, 0) << name;
    const char* a = slot >= 0 ? tessera::kCommands[slot].abi_alias : nullptr;
    return a ? a : "";
  };
  EXPECT_EQ(alias_of("glShaderSourceARB"), "glShaderSource");  // GLhandleARB is a GLuint
  EXPECT_EQ(alias_of("glDrawElementsInstancedARB"), "glDrawElementsInstanced");
  EXPECT_EQ(alias_of("glGetUniformfvARB"), "glGetUniformfv");
  EXPECT_EQ(alias_of("glShaderSource"), "");  // not an alias itself
  // No alias in the registry: glGetObjectParameterivARB covers shaders and programs both.
  EXPECT_EQ(alias_of("glGetObjectParameterivARB"), "");
}

TEST(Refuser, RefusedSlotsTakeTheirAbiAliasesSlot) {
  tessera::DispatchTable t{};
  tessera::Refuser refuser("not here");
  refuser.fill(t);
  static int calls = 0;
  t.glShaderSource = {[](void*, GLuint, GLsizei, const GLchar* const*, const GLint*) { ++calls; },
                      nullptr};
  refuser.alias_refused(t);
  const GLchar* text = "void main() {}";
  t.glShaderSourceARB(1, 1, &text, nullptr);
  EXPECT_EQ(calls, 1);
  // glGetUniformfv is refused itself: glGetUniformfvARB keeps its own refusal.
  EXPECT_NE(t.glGetUniformfvARB.self, t.glGetUniformfv.self);
}
