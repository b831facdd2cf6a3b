// The one logger of Linework (DESIGN.md section 8): every module writes through it, the
// command line sets its level (--log-level). Messages go to stderr as
// "[level] component: message" (spdlog inside; nothing of spdlog in this header).
#pragma once

#include <optional>
#include <string_view>

namespace linework::log {

enum class Level { kTrace, kDebug, kInfo, kWarn, kError, kOff };

void setLevel(Level level);
Level level();
/// "trace", "debug", "info", "warn", "error", "off"; nullopt for anything else.
std::optional<Level> parseLevel(std::string_view text);

/// Writes one line if `level` is at or above the current level. Thread-safe; never
/// throws.
void write(Level level, std::string_view component, std::string_view message) noexcept;

inline void debug(std::string_view component, std::string_view message) noexcept {
  write(Level::kDebug, component, message);
}
inline void info(std::string_view component, std::string_view message) noexcept {
  write(Level::kInfo, component, message);
}
inline void warn(std::string_view component, std::string_view message) noexcept {
  write(Level::kWarn, component, message);
}
inline void error(std::string_view component, std::string_view message) noexcept {
  write(Level::kError, component, message);
}

}  // namespace linework::log
