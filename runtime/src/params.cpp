#include "myoflow/runtime/params.hpp"

#include <charconv>
#include <set>

#include "myoflow/runtime/error.hpp"

namespace myoflow::runtime {

std::vector<ParamSpec> port_params(std::string_view prefix, std::string_view default_topic,
                                   std::string_view description, std::string_view direction, std::string_view type) {
  const std::string p(prefix);
  ParamSpec topic(p, std::string(default_topic), std::string(description));
  topic.port_direction = direction;
  topic.port_type = type;
  return {
      topic,
      {p + ".transport", "iox", "transport of " + p + ": iox (iceoryx shared memory) or dds (Cyclone DDS)"},
      {p + ".depth", "16", "queue depth of " + p + " (iox subscriber queue, DDS KEEP_LAST history), 1..256"},
      {p + ".overflow", "drop-oldest",
       "when the consumer of " + p + " is slow: drop-oldest (counted loss) or block (iox only)"},
  };
}

Params Params::parse(const std::vector<ParamSpec>& specs, const std::vector<std::string>& words) {
  Params p;
  std::set<std::string, std::less<>> given;
  for (const auto& s : specs) p.values_[s.key] = s.default_value;
  for (const auto& w : words) {
    const auto eq = w.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error(Exit::usage, "parameter '{}' is not of the form key=value", w);
    const std::string key = w.substr(0, eq);
    auto it = p.values_.find(key);
    if (it == p.values_.end()) {
      std::string known;
      for (const auto& s : specs) known += (known.empty() ? "" : ", ") + s.key;
      throw Error(Exit::usage, "unknown parameter '{}'; known parameters: {}", key, known);
    }
    it->second = w.substr(eq + 1);
    given.insert(key);
  }
  for (const auto& s : specs)
    if (s.required && !given.contains(s.key))
      throw Error(Exit::usage, "parameter '{}' is required ({})", s.key, s.description);
  return p;
}

std::string Params::help(std::string_view stage, const std::vector<ParamSpec>& specs) {
  std::string out = fmt::format("usage: {} [key=value ...]\n\nparameters:\n", stage);
  for (const auto& s : specs)
    out += fmt::format("  {:<22} {}{}\n", s.key + "=" + (s.required ? "<required>" : s.default_value),
                       "", s.description);
  return out;
}

std::string Params::describe(const std::vector<ParamSpec>& specs) {
  std::string out;
  auto field = [](const std::string& v) { return v.empty() ? std::string("-") : v; };
  for (const auto& s : specs)
    out += fmt::format("param\t{}\t{}\t{}\t{}\t{}\t{}\n", s.key, field(s.default_value), s.required ? 1 : 0,
                       field(s.port_direction), field(s.port_type), s.description);
  return out;
}

const std::string& Params::str(std::string_view key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw Error(Exit::software, "parameter '{}' was never declared", key);
  return it->second;
}

std::int64_t Params::integer(std::string_view key) const {
  const std::string& v = str(key);
  std::int64_t out = 0;
  auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  if (ec != std::errc{} || end != v.data() + v.size() || v.empty())
    throw Error(Exit::usage, "parameter {}={} is not an integer", key, v);
  return out;
}

double Params::real(std::string_view key) const {
  const std::string& v = str(key);
  double out = 0;
  auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  if (ec != std::errc{} || end != v.data() + v.size() || v.empty())
    throw Error(Exit::usage, "parameter {}={} is not a number", key, v);
  return out;
}

bool Params::flag(std::string_view key) const {
  const std::string& v = str(key);
  if (v == "true" || v == "1" || v == "yes") return true;
  if (v == "false" || v == "0" || v == "no") return false;
  throw Error(Exit::usage, "parameter {}={} is not a flag (true/false)", key, v);
}

PortConfig Params::port(std::string_view prefix) const {
  const std::string p(prefix);
  PortConfig c;
  c.topic = str(p);
  c.backend = parse_backend(str(p + ".transport"));
  const auto depth = integer(p + ".depth");
  if (depth < 1 || depth > 256)
    throw Error(Exit::usage, "parameter {}.depth={} is outside 1..256 (iceoryx's queue limit)", p, depth);
  c.depth = static_cast<std::uint32_t>(depth);
  c.overflow = parse_overflow(str(p + ".overflow"));
  if (c.topic.empty() || c.topic.size() >= 32)
    throw Error(Exit::usage, "topic name {}='{}' must have 1 to 31 characters", p, c.topic);
  return c;
}

}  // namespace myoflow::runtime
