#include "tessera/log.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>

namespace tessera {
namespace {

LogLevel level_from_env() {
  const char* v = std::getenv("CR_LOG_LEVEL");
  if (!v || !*v) return LogLevel::kWarn;
  if (!std::strcmp(v, "error")) return LogLevel::kError;
  if (!std::strcmp(v, "warn")) return LogLevel::kWarn;
  if (!std::strcmp(v, "info")) return LogLevel::kInfo;
  if (!std::strcmp(v, "debug")) return LogLevel::kDebug;
  std::string m = "tessera: CR_LOG_LEVEL='" + std::string(v) +
                  "' is not a level (error, warn, info, debug); using warn\n";
  (void)!write(2, m.data(), m.size());
  return LogLevel::kWarn;
}

LogLevel current_level() {
  static const LogLevel level = level_from_env();
  return level;
}

}  // namespace

bool log_enabled(LogLevel level) {
  return level <= current_level();
}

void log(LogLevel level, std::string_view message) {
  if (!log_enabled(level)) return;
  // One write per message so lines of different threads and processes do not interleave.
  std::string line = "tessera: ";
  if (level == LogLevel::kError) line += "error: ";
  line.append(message);
  if (line.back() != '\n') line += '\n';
  (void)!write(2, line.data(), line.size());
}

}  // namespace tessera
