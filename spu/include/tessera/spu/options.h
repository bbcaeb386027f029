#pragma once

#include <map>
#include <string>
#include <variant>
#include <vector>

namespace tessera {

enum class OptionType { kBool, kInt, kFloat, kString, kEnum };

// One option an SPU accepts: its schema, shown by error messages and by `crspu --list`.
struct OptionSpec {
  const char* name;
  OptionType type;
  const char* default_value;
  const char* help;               // one line
  const char* choices = nullptr;  // kEnum: "a|b|c"
};

const char* option_type_name(OptionType t);

// Validated option values of one SPU instance; every option of the schema has a value.
class OptionValues {
 public:
  using Value = std::variant<bool, long long, double, std::string>;
  // Checks `settings` (name -> text) against `schema`; on error returns false with a message
  // naming the SPU, the option and what is allowed.
  bool parse(const std::string& spu, const OptionSpec* schema, std::size_t count,
             const std::map<std::string, std::string>& settings, std::string* error);

  bool get_bool(const std::string& name) const;
  long long get_int(const std::string& name) const;
  double get_float(const std::string& name) const;
  const std::string& get_string(const std::string& name) const;  // kString and kEnum

 private:
  const Value& at(const std::string& name) const;
  std::map<std::string, Value> values_;
};

}  // namespace tessera
