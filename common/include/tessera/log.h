#pragma once

#include <string_view>

namespace tessera {

enum class LogLevel { kError = 0, kWarn = 1, kInfo = 2, kDebug = 3 };

// Messages go to stderr as "tessera: <message>", or "tessera[<who>]: <message>". The level
// comes from CR_LOG_LEVEL (error, warn, info, debug; default warn) on first use.
void log(LogLevel level, std::string_view message);
bool log_enabled(LogLevel level);

inline void log_error(std::string_view m) {
  log(LogLevel::kError, m);
}
inline void log_warn(std::string_view m) {
  log(LogLevel::kWarn, m);
}
inline void log_info(std::string_view m) {
  log(LogLevel::kInfo, m);
}

}  // namespace tessera
