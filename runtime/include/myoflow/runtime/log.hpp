#pragma once
// Logging: one line per event on stderr, "text" (human) or "json" (one object per line).
// Level and format come from MYOFLOW_LOG (error|warn|info|debug) and MYOFLOW_LOG_FORMAT
// (text|json), or from set_level()/set_format(). Thread-safe: each line is one write(2).
// Not for the hot path: log counts, not events, from there.

#include <string_view>

#include <fmt/format.h>

namespace myoflow::log {

enum class Level { error = 0, warn = 1, info = 2, debug = 3 };
enum class Format { text, json };

void set_level(Level level) noexcept;
void set_format(Format format) noexcept;
/// Name shown in every line of this process (the node id), at most 31 characters kept.
void set_source(std::string_view name) noexcept;
Level level() noexcept;
/// Parses "error|warn|info|debug"; throws Error on anything else.
Level parse_level(std::string_view text);
Format parse_format(std::string_view text);

void write(Level level, std::string_view message) noexcept;

template <class... Args> void error(fmt::format_string<Args...> f, Args&&... args) {
  write(Level::error, fmt::format(f, std::forward<Args>(args)...));
}
template <class... Args> void warn(fmt::format_string<Args...> f, Args&&... args) {
  if (level() >= Level::warn) write(Level::warn, fmt::format(f, std::forward<Args>(args)...));
}
template <class... Args> void info(fmt::format_string<Args...> f, Args&&... args) {
  if (level() >= Level::info) write(Level::info, fmt::format(f, std::forward<Args>(args)...));
}
template <class... Args> void debug(fmt::format_string<Args...> f, Args&&... args) {
  if (level() >= Level::debug) write(Level::debug, fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace myoflow::log
