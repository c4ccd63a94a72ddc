#include "myoflow/runtime/log.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "myoflow/runtime/error.hpp"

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

void append_json_string(fmt::memory_buffer& out, std::string_view s) {
  out.push_back('"');
  for (char c : s) {
    switch (c) {
      case '"': fmt::format_to(std::back_inserter(out), "\\\""); break;
      case '\\': fmt::format_to(std::back_inserter(out), "\\\\"); break;
      case '\n': fmt::format_to(std::back_inserter(out), "\\n"); break;
      case '\t': fmt::format_to(std::back_inserter(out), "\\t"); break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          fmt::format_to(std::back_inserter(out), "\\u{:04x}", static_cast<unsigned>(c));
        else
          out.push_back(c);
    }
  }
  out.push_back('"');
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
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    tm utc{};
    gmtime_r(&ts.tv_sec, &utc);
    fmt::memory_buffer out;
    if (g_format == Format::json) {
      fmt::format_to(std::back_inserter(out),
                     R"({{"time":"{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:06}Z","level":"{}","source":)",
                     utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                     ts.tv_nsec / 1000, level_name(l));
      append_json_string(out, g_source);
      fmt::format_to(std::back_inserter(out), R"(,"pid":{},"message":)", getpid());
      append_json_string(out, message);
      fmt::format_to(std::back_inserter(out), "}}\n");
    } else {
      fmt::format_to(std::back_inserter(out), "{:02}:{:02}:{:02}.{:03} {:<5} {}[{}] {}\n", utc.tm_hour,
                     utc.tm_min, utc.tm_sec, ts.tv_nsec / 1'000'000, level_name(l), g_source, getpid(),
                     message);
    }
    // One write per line, so lines of concurrent threads and processes do not interleave.
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, out.data(), out.size());
  } catch (...) {
    // A logger must not throw into its caller; a line lost to allocation failure is acceptable.
  }
}

}  // namespace myoflow::log
