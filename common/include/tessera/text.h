#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace tessera {

// Splits on `sep`, trimming blanks around each piece and dropping empty pieces.
std::vector<std::string> split(std::string_view s, char sep);
std::string trim(std::string_view s);
// Shell-style glob: '*' any run, '?' one character.
bool glob_match(std::string_view pattern, std::string_view text);
std::string join(const std::vector<std::string>& parts, std::string_view sep);

}  // namespace tessera
