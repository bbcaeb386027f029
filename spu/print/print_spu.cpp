// print: one line per call with its arguments, then the call goes on down the chain.

#include "print_spu.h"

#include <cerrno>
#include <cinttypes>
#include <cstring>

#include "tessera/dispatch/enum_names.h"
#include "tessera/text.h"

namespace tessera::print {

Line::Line(const char* name) : text_(name) {
  text_ += '(';
}

Line::~Line() = default;

void Line::next_arg() {
  if (!first_) text_ += ", ";
  first_ = false;
}

void Line::enumeration(unsigned int v, const char* group) {
  next_arg();
  if (const char* n = enum_name(v, group)) {
    text_ += n;
  } else {
    char b[16];
    std::snprintf(b, sizeof b, "0x%x", v);
    text_ += b;
  }
}

void Line::bitfield(unsigned int v, const char* group) {
  next_arg();
  if (v == 0) {
    text_ += "0";
    return;
  }
  // Named bits of the group joined with '|'; bits without a name stay as hex.
  bool first = true;
  for (unsigned bit = 0; bit < 32; ++bit) {
    unsigned int b = 1u << bit;
    if (!(v & b)) continue;
    if (!first) text_ += '|';
    first = false;
    const char* n = enum_name(b, group);
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%x", b);
    text_ += n ? n : buf;
  }
}

void Line::internal_format(int v) {
  // GL 1.0 allowed 1..4 (component counts) where later versions take format enums.
  if (v >= 1 && v <= 4) return integer(v);
  enumeration(static_cast<unsigned int>(v), "InternalFormat");
}

void Line::boolean(unsigned char v) {
  next_arg();
  text_ += v == 0 ? "GL_FALSE" : v == 1 ? "GL_TRUE" : std::to_string(v);
}

void Line::integer(long long v) {
  next_arg();
  text_ += std::to_string(v);
}

void Line::uinteger(unsigned long long v) {
  next_arg();
  text_ += std::to_string(v);
}

void Line::hex(unsigned long long v) {
  next_arg();
  char b[24];
  std::snprintf(b, sizeof b, "0x%llx", v);
  text_ += b;
}

void Line::real(double v) {
  next_arg();
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  text_ += b;
}

void Line::ptr(const void* p) {
  next_arg();
  if (!p) {
    text_ += "NULL";
    return;
  }
  char b[24];
  std::snprintf(b, sizeof b, "%p", p);
  text_ += b;
}

void Line::str(const char* s) {
  next_arg();
  if (!s) {
    text_ += "NULL";
    return;
  }
  // Strings are shown in part, escaped: a log line stays one line.
  text_ += '"';
  size_t n = 0;
  for (; s[n] && n < 80; ++n) {
    unsigned char c = static_cast<unsigned char>(s[n]);
    if (c == '"' || c == '\\') {
      text_ += '\\';
      text_ += static_cast<char>(c);
    } else if (c < 32 || c > 126) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      text_ += b;
    } else {
      text_ += static_cast<char>(c);
    }
  }
  text_ += s[n] ? "\"..." : "\"";
}

void Line::result() {
  if (!closed_) text_ += ')';
  closed_ = true;
  text_ += " = ";
  first_ = true;
}

const std::string& Line::finish() {
  if (!closed_) text_ += ')';
  closed_ = true;
  text_ += '\n';
  return text_;
}

PrintSpu::PrintSpu(const SpuArgs& args, std::FILE* out, bool owns, std::vector<std::string> filter)
    : next_(args.next), out_(out), owns_(owns), filter_(std::move(filter)) {
  table = args.next;
  install_print_functions(table, this);
}

PrintSpu::~PrintSpu() {
  shutdown();
}

void PrintSpu::shutdown() {
  std::lock_guard lock(mu_);
  if (!out_) return;
  std::fflush(out_);
  if (owns_) std::fclose(out_);
  out_ = nullptr;
}

bool PrintSpu::wants(std::size_t slot) const {
  for (const std::string& p : filter_) {
    if (glob_match(p, kCommands[slot].name)) return true;
  }
  return false;
}

void PrintSpu::emit(Line& line) {
  const std::string& s = line.finish();
  std::lock_guard lock(mu_);
  if (!out_) return;
  std::fwrite(s.data(), 1, s.size(), out_);
  // Frame and sync points flush, so a log is complete up to the last frame even when the
  // program is killed (glxgears never exits by itself).
  if (s.compare(0, 14, "glXSwapBuffers") == 0 || s.compare(0, 8, "glFinish") == 0 ||
      s.compare(0, 7, "glFlush") == 0)
    std::fflush(out_);
}

namespace {

const OptionSpec kOptions[] = {
    {"file", OptionType::kString, "stderr", "where the lines go: a path, or stderr"},
    {"filter", OptionType::kString, "*",
     "comma-separated name patterns (glob: * and ?) of the commands to print"},
};

std::unique_ptr<Spu> create(const SpuArgs& args, std::string* error) {
  const std::string& file = args.options.get_string("file");
  std::FILE* out = stderr;
  bool owns = false;
  if (file != "stderr" && file != "-") {
    out = std::fopen(file.c_str(), "w");
    if (!out) {
      *error = "cannot open file '" + file + "': " + std::strerror(errno);
      return nullptr;
    }
    owns = true;
  }
  std::vector<std::string> filter = split(args.options.get_string("filter"), ',');
  return std::make_unique<PrintSpu>(args, out, owns, std::move(filter));
}

const SpuDescriptor kDescriptor{kSpuAbi,
                                kDispatchAbi,
                                "print",
                                "logs one line per call with its arguments, then passes it on",
                                false,
                                kOptions,
                                std::size(kOptions),
                                &create};

}  // namespace
}  // namespace tessera::print

TESSERA_SPU_EXPORT(tessera::print::kDescriptor)
