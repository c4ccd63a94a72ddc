#include "myoflow/runtime/log.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/text.hpp"

namespace myoflow::log {
namespace {

Level level_from_env() noexcept {
  const char* v = std::getenv("MYOFLOW_LOG");
  if (v == nullptr) return Level::info;
  try {
    return parse_level(v);
  } catch (const Error&) {
    return Level::info;
  }
}
Format format_from_env() noexcept {
  const char* v = std::getenv("MYOFLOW_LOG_FORMAT");
  return (v != nullptr && std::string_view(v) == "json") ? Format::json : Format::text;
}

std::atomic<Level> g_level{level_from_env()};
std::atomic<Format> g_format{format_from_env()};
char g_source[32] = "myoflow";

constexpr std::string_view level_name(Level l) {
  switch (l) {
    case Level::error: return "error";
    case Level::warn: return "warn";
    case Level::info: return "info";
    case Level::debug: return "debug";
  }
  return "?";
}

}  // namespace

void set_level(Level l) noexcept { g_level = l; }
void set_format(Format f) noexcept { g_format = f; }
Level level() noexcept { return g_level.load(std::memory_order_relaxed); }
void set_source(std::string_view name) noexcept {
  const std::size_t n = std::min(name.size(), sizeof g_source - 1);
  std::memcpy(g_source, name.data(), n);
  g_source[n] = '\0';
}

Level parse_level(std::string_view t) {
  if (t == "error") return Level::error;
  if (t == "warn") return Level::warn;
  if (t == "info") return Level::info;
  if (t == "debug") return Level::debug;
  throw Error(Exit::usage, "log level '{}' is not one of error, warn, info, debug", t);
}
Format parse_format(std::string_view t) {
  if (t == "text") return Format::text;
  if (t == "json") return Format::json;
  throw Error(Exit::usage, "log format '{}' is not one of text, json", t);
}

void write(Level l, std::string_view message) noexcept {
  try {
    const std::string now = runtime::utc_now_iso8601(6);  // 2026-12-24T03:50:12.123456Z
    fmt::memory_buffer out;
    if (g_format == Format::json) {
      fmt::format_to(std::back_inserter(out), R"({{"time":"{}","level":"{}","source":{},"pid":{},"message":{}}})" "\n",
                     now, level_name(l), runtime::json_quote(g_source), getpid(), runtime::json_quote(message));
    } else {
      fmt::format_to(std::back_inserter(out), "{} {:<5} {}[{}] {}\n", std::string_view(now).substr(11, 12),
                     level_name(l), g_source, getpid(), message);
    }
    // One write per line, so lines of concurrent threads and processes do not interleave.
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, out.data(), out.size());
  } catch (...) {
    // A logger must not throw into its caller; a line lost to allocation failure is acceptable.
  }
}

}  // namespace myoflow::log
