// Adaptation policies (policy.hpp).

#include "myoflow/adapt/policy.hpp"

#include <charconv>
#include <cmath>
#include <string_view>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {
namespace {

constexpr const char* accepted = "end, session, command, every:<s> or start:<s>,every:<s> (seconds of data, > 0)";

// A positive finite number of seconds after `key:`; the whole of `text` must be used.
double seconds_after(std::string_view text, std::string_view key, const std::string& whole) {
  if (!text.starts_with(key)) throw Error(Exit::usage, "policy={}: expected '{}' in '{}'; accepted: {}", whole, key, text, accepted);
  text.remove_prefix(key.size());
  double v = 0;
  const auto [end, err] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (err != std::errc() || end != text.data() + text.size() || !std::isfinite(v) || !(v > 0))
    throw Error(Exit::usage, "policy={}: '{}' is not a positive number of seconds; accepted: {}", whole, text, accepted);
  return v;
}

}  // namespace

Policy parse_policy(const std::string& text) {
  Policy p;
  const std::string_view t = text;
  if (t == "end") return p;
  if (t == "session") {
    p.kind = Policy::Kind::session;
    return p;
  }
  if (t == "command") {
    p.kind = Policy::Kind::command;
    return p;
  }
  p.kind = Policy::Kind::within;
  if (t.starts_with("every:")) {
    p.start_s = p.every_s = seconds_after(t, "every:", text);
    return p;
  }
  if (t.starts_with("start:")) {
    const auto comma = t.find(',');
    if (comma == std::string_view::npos)
      throw Error(Exit::usage, "policy={}: start:<s> needs ',every:<s>' after it; accepted: {}", text, accepted);
    p.start_s = seconds_after(t.substr(0, comma), "start:", text);
    p.every_s = seconds_after(t.substr(comma + 1), "every:", text);
    return p;
  }
  throw Error(Exit::usage, "policy={} is not one of {}", text, accepted);
}

bool Policy::due(std::uint64_t rows, std::uint64_t adapted_at, double hop_s) const {
  if (kind != Kind::within || !(hop_s > 0)) return false;
  const auto start_rows = static_cast<std::uint64_t>(std::llround(start_s / hop_s));
  const auto every_rows = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(every_s / hop_s)));
  if (adapted_at == 0) return rows >= std::max<std::uint64_t>(start_rows, 1);
  return rows >= adapted_at + every_rows;
}

std::uint64_t FirstResponses::next_due(std::uint64_t last_at) const {
  if (last_at == 0) return first;
  if (again == Again::hold && last_at < cycle) return last_at + std::max<std::uint64_t>(hold, 1);
  return 2 * last_at;
}

std::string Policy::describe() const {
  switch (kind) {
    case Kind::end: return "end";
    case Kind::session: return "session";
    case Kind::command: return "command";
    case Kind::within: return fmt::format("start:{},every:{}", start_s, every_s);
  }
  return "?";
}

}  // namespace myoflow::adapt
