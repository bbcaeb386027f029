#include "frag_coord.h"

#include <cctype>
#include <cstring>
#include <vector>

namespace tessera::tilesort {
namespace {

bool ident_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}

// Positions of gl_FragCoord as a whole identifier, outside comments.
std::vector<std::size_t> uses(const std::string& s) {
  static const std::string kName = "gl_FragCoord";
  std::vector<std::size_t> at;
  for (std::size_t i = 0; i < s.size();) {
    if (s.compare(i, 2, "//") == 0) {
      i = s.find('\n', i);
      if (i == std::string::npos) break;
      continue;
    }
    if (s.compare(i, 2, "/*") == 0) {
      i = s.find("*/", i + 2);
      if (i == std::string::npos) break;
      i += 2;
      continue;
    }
    if (s.compare(i, kName.size(), kName) == 0 && (i == 0 || !ident_char(s[i - 1])) &&
        (i + kName.size() >= s.size() || !ident_char(s[i + kName.size()]))) {
      at.push_back(i);
      i += kName.size();
      continue;
    }
    ++i;
  }
  return at;
}

// Where the declaration can go: after the #version and #extension lines, which must come
// first.
std::size_t after_directives(const std::string& s) {
  std::size_t insert = 0, line = 0;
  while (line < s.size()) {
    std::size_t end = s.find('\n', line);
    std::size_t next = end == std::string::npos ? s.size() : end + 1;
    std::size_t p = line;
    while (p < next && (s[p] == ' ' || s[p] == '\t')) ++p;
    if (s.compare(p, 8, "#version") == 0 || s.compare(p, 10, "#extension") == 0) insert = next;
    line = next;
  }
  return insert;
}

}  // namespace

bool rewrite_frag_coord(const std::string& source, std::string* out, bool es_context) {
  std::vector<std::size_t> at = uses(source);
  if (at.empty()) return false;
  // A redeclaration ("layout(origin_upper_left) in vec4 gl_FragCoord;") cannot be rewritten.
  for (std::size_t i : at) {
    std::size_t p = i;
    while (p > 0 && std::isspace(static_cast<unsigned char>(source[p - 1]))) --p;
    if (p >= 4 && source.compare(p - 4, 4, "vec4") == 0) return false;
  }
  const std::string use = std::string("vec4((gl_FragCoord.xy + ") + kFragCoordUniform + ".xy) * " +
                          kFragCoordUniform + ".zw, gl_FragCoord.zw)";
  std::size_t insert = after_directives(source);
  std::size_t version = source.find("#version");
  bool es =
      es_context || (version != std::string::npos &&
                     source.substr(version, source.find('\n', version) - version).find(" es") !=
                         std::string::npos);
  std::string r;
  r.reserve(source.size() + at.size() * use.size() + 64);
  std::size_t from = 0;
  bool declared = false;
  auto declare = [&] {
    if (declared) return;
    declared = true;
    // GLSL ES has no default float precision in fragment shaders.
    r += std::string("uniform ") + (es ? "highp " : "") + "vec4 " + kFragCoordUniform + ";\n";
  };
  for (std::size_t i : at) {
    if (!declared && insert <= i) {
      r.append(source, from, insert - from);
      from = insert;
      declare();
    }
    r.append(source, from, i - from);
    r += use;
    from = i + std::strlen("gl_FragCoord");
  }
  if (!declared) {
    // Only possible when a directive follows a use, which GLSL does not allow anyway.
    return false;
  }
  r.append(source, from, std::string::npos);
  *out = std::move(r);
  return true;
}

}  // namespace tessera::tilesort
