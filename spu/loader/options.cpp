#include "tessera/spu/options.h"

#include <cerrno>
#include <cstdlib>
#include <stdexcept>

#include "tessera/text.h"

namespace tessera {

const char* option_type_name(OptionType t) {
  switch (t) {
    case OptionType::kBool:
      return "bool";
    case OptionType::kInt:
      return "int";
    case OptionType::kFloat:
      return "float";
    case OptionType::kString:
      return "string";
    case OptionType::kEnum:
      return "enum";
  }
  return "?";
}

namespace {

bool convert(const OptionSpec& s, const std::string& text, OptionValues::Value* v,
             std::string* why) {
  switch (s.type) {
    case OptionType::kBool:
      if (text == "1" || text == "true" || text == "yes" || text == "on") {
        *v = true;
      } else if (text == "0" || text == "false" || text == "no" || text == "off") {
        *v = false;
      } else {
        *why = "a bool (true/false, yes/no, on/off, 1/0)";
        return false;
      }
      return true;
    case OptionType::kInt: {
      errno = 0;
      char* end = nullptr;
      long long n = std::strtoll(text.c_str(), &end, 0);
      if (text.empty() || *end || errno) {
        *why = "an integer";
        return false;
      }
      *v = n;
      return true;
    }
    case OptionType::kFloat: {
      errno = 0;
      char* end = nullptr;
      double d = std::strtod(text.c_str(), &end);
      if (text.empty() || *end || errno) {
        *why = "a number";
        return false;
      }
      *v = d;
      return true;
    }
    case OptionType::kString:
      *v = text;
      return true;
    case OptionType::kEnum:
      for (const std::string& c : split(s.choices ? s.choices : "", '|')) {
        if (c == text) {
          *v = text;
          return true;
        }
      }
      *why = std::string("one of ") + (s.choices ? s.choices : "");
      return false;
  }
  return false;
}

}  // namespace

bool OptionValues::parse(const std::string& spu, const OptionSpec* schema, std::size_t count,
                         const std::map<std::string, std::string>& settings, std::string* error) {
  values_.clear();
  for (const auto& [name, text] : settings) {
    const OptionSpec* spec = nullptr;
    for (std::size_t i = 0; i < count; ++i) {
      if (name == schema[i].name) spec = &schema[i];
    }
    if (!spec) {
      std::vector<std::string> names;
      for (std::size_t i = 0; i < count; ++i) names.push_back(schema[i].name);
      *error = "SPU '" + spu + "' has no option '" + name +
               "' (its options: " + (names.empty() ? std::string("none") : join(names, ", ")) + ")";
      return false;
    }
  }
  for (std::size_t i = 0; i < count; ++i) {
    const OptionSpec& s = schema[i];
    auto it = settings.find(s.name);
    const std::string& text = it != settings.end() ? it->second : std::string(s.default_value);
    Value v;
    std::string why;
    if (!convert(s, text, &v, &why)) {
      *error = "SPU '" + spu + "' option '" + s.name + "' = '" + text + "': expected " + why;
      return false;
    }
    values_[s.name] = std::move(v);
  }
  return true;
}

const OptionValues::Value& OptionValues::at(const std::string& name) const {
  auto it = values_.find(name);
  // A missing name is a bug in the SPU (it asked for an option its schema lacks).
  if (it == values_.end()) throw std::logic_error("SPU asked for undeclared option " + name);
  return it->second;
}

bool OptionValues::get_bool(const std::string& n) const {
  return std::get<bool>(at(n));
}
long long OptionValues::get_int(const std::string& n) const {
  return std::get<long long>(at(n));
}
double OptionValues::get_float(const std::string& n) const {
  return std::get<double>(at(n));
}
const std::string& OptionValues::get_string(const std::string& n) const {
  return std::get<std::string>(at(n));
}

}  // namespace tessera
