#include "myoflow/runtime/params.hpp"

#include <charconv>
#include <cmath>
#include <set>

#include "myoflow/runtime/error.hpp"

namespace myoflow::runtime {
namespace {

bool parse_int(std::string_view v, std::int64_t& out) {
  auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return !v.empty() && ec == std::errc{} && end == v.data() + v.size();
}

bool parse_real(std::string_view v, double& out) {
  auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return !v.empty() && ec == std::errc{} && end == v.data() + v.size();
}

bool parse_flag(std::string_view v, bool& out) {
  if (v == "true" || v == "1" || v == "yes") return out = true, true;
  if (v == "false" || v == "0" || v == "no") return out = false, true;
  return false;
}

std::string choice_names(const ParamSpec& s) {
  std::string out;
  for (const auto& c : s.choices) out += (out.empty() ? "" : ", ") + c.name;
  return out;
}

// A default its own spec refuses is a stage's bug, found by every run and every --describe.
void check_defaults(const std::vector<ParamSpec>& specs) {
  for (const auto& s : specs)
    if (!s.default_value.empty())
      if (const auto problem = value_problem(s, s.default_value); !problem.empty())
        throw Error(Exit::software, "parameter {} is declared with the default {}, which {}", s.key, s.default_value,
                    problem);
}

}  // namespace

std::string_view kind_name(ParamKind k) noexcept {
  switch (k) {
    case ParamKind::text: return "text";
    case ParamKind::integer: return "integer";
    case ParamKind::real: return "real";
    case ParamKind::flag: return "flag";
    case ParamKind::choice: return "choice";
  }
  return "text";
}

bool Range::contains(double v) const noexcept {
  const bool above_low = low_open ? v > low : v >= low;
  const bool below_high = high_open ? v < high : v <= high;
  return above_low && below_high;
}

bool Range::bounded() const noexcept { return std::isfinite(low) || std::isfinite(high); }

std::string Range::text() const {
  return fmt::format("{}{}, {}{}", low_open ? '(' : '[', low, high, high_open ? ')' : ']');
}

bool Range::parse(std::string_view t, Range& out) {
  if (t.size() < 5 || (t.front() != '[' && t.front() != '(') || (t.back() != ']' && t.back() != ')')) return false;
  const auto comma = t.find(", ");
  if (comma == std::string_view::npos) return false;
  Range r;
  r.low_open = t.front() == '(';
  r.high_open = t.back() == ')';
  if (!parse_real(t.substr(1, comma - 1), r.low) || !parse_real(t.substr(comma + 2, t.size() - comma - 3), r.high))
    return false;
  out = r;
  return true;
}

ParamSpec ParamSpec::integer(std::string key, std::int64_t def, Range range, std::string desc) {
  ParamSpec s(std::move(key), std::to_string(def), std::move(desc));
  s.kind = ParamKind::integer;
  s.range = range;
  return s;
}

ParamSpec ParamSpec::real(std::string key, double def, Range range, std::string desc) {
  ParamSpec s(std::move(key), fmt::format("{}", def), std::move(desc));
  s.kind = ParamKind::real;
  s.range = range;
  return s;
}

ParamSpec ParamSpec::flag(std::string key, bool def, std::string desc) {
  ParamSpec s(std::move(key), def ? "true" : "false", std::move(desc));
  s.kind = ParamKind::flag;
  return s;
}

ParamSpec ParamSpec::choice(std::string key, std::string def, std::vector<ParamChoice> choices, std::string desc) {
  ParamSpec s(std::move(key), std::move(def), std::move(desc));
  s.kind = ParamKind::choice;
  s.choices = std::move(choices);
  return s;
}

std::string value_problem(const ParamSpec& s, std::string_view v) {
  switch (s.kind) {
    case ParamKind::text: return {};
    case ParamKind::integer: {
      std::int64_t i = 0;
      if (!parse_int(v, i)) return "is not an integer";
      return s.range.contains(static_cast<double>(i)) ? std::string() : "is outside " + s.range.text();
    }
    case ParamKind::real: {
      double d = 0;
      if (!parse_real(v, d) || !std::isfinite(d)) return "is not a finite number";
      return s.range.contains(d) ? std::string() : "is outside " + s.range.text();
    }
    case ParamKind::flag: {
      bool b = false;
      return parse_flag(v, b) ? std::string() : "is not a flag (true or false)";
    }
    case ParamKind::choice:
      for (const auto& c : s.choices)
        if (c.name == v) return {};
      return "is not one of " + choice_names(s);
  }
  return {};
}

ParamSpec wait_for_subscribers_param() {
  return ParamSpec::real("wait_for_subscribers_s", 0, Range::at_least(0),
                         "before reporting ready (and before the end of stream, if none is connected), wait this "
                         "long for a subscriber on out");
}

std::vector<ParamSpec> port_params(std::string_view prefix, std::string_view default_topic,
                                   std::string_view description, std::string_view direction, std::string_view type) {
  const std::string p(prefix);
  ParamSpec topic(p, std::string(default_topic), std::string(description));
  topic.port_direction = direction;
  topic.port_type = type;
  return {
      topic,
      ParamSpec::choice(p + ".transport", "iox",
                        {{"iox", "iceoryx shared memory, one machine"},
                         {"dds", "Cyclone DDS: shared memory where configured, else the network"}},
                        "transport of " + p),
      ParamSpec::integer(p + ".depth", 16, Range::closed(1, 256),
                         "queue depth of " + p + " (iox subscriber queue, DDS KEEP_LAST history; iceoryx's limit is 256)"),
      ParamSpec::choice(p + ".overflow", "drop-oldest",
                        {{"drop-oldest", "the oldest queued message is dropped, and counted"},
                         {"block", "the producer waits (iox only)"}},
                        "when the consumer of " + p + " is slow"),
  };
}

Params Params::parse(const std::vector<ParamSpec>& specs, const std::vector<std::string>& words) {
  Params p;
  std::set<std::string, std::less<>> given;
  check_defaults(specs);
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
  for (const auto& s : specs) {
    if (s.required && !given.contains(s.key))
      throw Error(Exit::usage, "parameter '{}' is required ({})", s.key, s.description);
    if (given.contains(s.key))
      if (const auto problem = value_problem(s, p.values_.at(s.key)); !problem.empty())
        throw Error(Exit::usage, "parameter {}={} {}", s.key, p.values_.at(s.key), problem);
  }
  return p;
}

std::string Params::help(std::string_view stage, const std::vector<ParamSpec>& specs) {
  std::string out = fmt::format("usage: {} [key=value ...]\n\nparameters:\n", stage);
  for (const auto& s : specs) {
    std::string what = s.description;
    if ((s.kind == ParamKind::integer || s.kind == ParamKind::real) && s.range.bounded())
      what += fmt::format(" {} in {}", kind_name(s.kind), s.range.text());
    out += fmt::format("  {:<22} {}\n", s.key + "=" + (s.required ? "<required>" : s.default_value), what);
    for (const auto& c : s.choices) out += fmt::format("  {:<24} {:<12} {}\n", "", c.name, c.description);
  }
  return out;
}

std::string Params::describe(const std::vector<ParamSpec>& specs) {
  check_defaults(specs);
  std::string out;
  auto field = [](const std::string& v) { return v.empty() ? std::string("-") : v; };
  for (const auto& s : specs) {
    const bool numeric = s.kind == ParamKind::integer || s.kind == ParamKind::real;
    out += fmt::format("param\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n", s.key, field(s.default_value), s.required ? 1 : 0,
                       field(s.port_direction), field(s.port_type), kind_name(s.kind),
                       numeric ? s.range.text() : std::string("-"), s.description);
    for (const auto& c : s.choices) out += fmt::format("choice\t{}\t{}\t{}\n", s.key, c.name, c.description);
  }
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
  if (!parse_int(v, out)) throw Error(Exit::usage, "parameter {}={} is not an integer", key, v);
  return out;
}

double Params::real(std::string_view key) const {
  const std::string& v = str(key);
  double out = 0;
  if (!parse_real(v, out) || !std::isfinite(out)) throw Error(Exit::usage, "parameter {}={} is not a finite number", key, v);
  return out;
}

bool Params::flag(std::string_view key) const {
  const std::string& v = str(key);
  bool out = false;
  if (!parse_flag(v, out)) throw Error(Exit::usage, "parameter {}={} is not a flag (true or false)", key, v);
  return out;
}

PortConfig Params::port(std::string_view prefix) const {
  const std::string p(prefix);
  PortConfig c;
  c.topic = str(p);
  c.backend = parse_backend(str(p + ".transport"));
  c.depth = static_cast<std::uint32_t>(integer(p + ".depth"));  // its spec holds it to 1..256
  c.overflow = parse_overflow(str(p + ".overflow"));
  if (c.topic.empty() || c.topic.size() >= 32)
    throw Error(Exit::usage, "topic name {}='{}' must have 1 to 31 characters", p, c.topic);
  return c;
}

}  // namespace myoflow::runtime
