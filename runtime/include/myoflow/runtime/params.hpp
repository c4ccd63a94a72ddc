#pragma once
// Stage parameters: `key=value` words on the command line, the same words a graph file's node
// parameters and its command-line overrides become. Each stage declares its parameters once,
// as GStreamer elements declare properties: key, kind (text, integer, real, flag or one of named
// choices), default, range, description. A value that is not of its kind, outside its range or
// not one of its choices is refused when the stage starts, and by `myoflow graph check` at the
// file, line and column of the value before anything starts (the stage's `--describe` carries
// the kinds); anything undeclared is refused with the list of what is known.

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "myoflow/runtime/transport.hpp"

namespace myoflow::runtime {

enum class ParamKind : std::uint8_t { text, integer, real, flag, choice };

std::string_view kind_name(ParamKind k) noexcept;  // "text", "integer", "real", "flag", "choice"

/// The values a number may take: an interval, each end closed or open, -inf/inf for none.
struct Range {
  double low = -std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
  bool low_open = false, high_open = false;

  static Range closed(double lo, double hi) noexcept { return {lo, hi, false, false}; }
  static Range open(double lo, double hi) noexcept { return {lo, hi, true, true}; }
  static Range at_least(double lo) noexcept { return {lo, std::numeric_limits<double>::infinity(), false, true}; }
  static Range above(double lo) noexcept { return {lo, std::numeric_limits<double>::infinity(), true, true}; }
  static Range any() noexcept { return {}; }

  bool contains(double v) const noexcept;
  bool bounded() const noexcept;  // false for any()
  std::string text() const;       // "[1, 256]", "(0, 1)", "[0, inf)"
  /// The inverse of text(); false if `t` is not of that form.
  static bool parse(std::string_view t, Range& out);
};

struct ParamChoice {
  std::string name, description;
};

struct ParamSpec {
  /// A text parameter (any value), as most topic names, paths and lists are.
  ParamSpec(std::string k, std::string def, std::string desc, bool req = false)
      : key(std::move(k)), default_value(std::move(def)), description(std::move(desc)), required(req) {}

  static ParamSpec integer(std::string key, std::int64_t def, Range range, std::string desc);
  static ParamSpec real(std::string key, double def, Range range, std::string desc);
  static ParamSpec flag(std::string key, bool def, std::string desc);
  static ParamSpec choice(std::string key, std::string def, std::vector<ParamChoice> choices, std::string desc);

  std::string key;
  std::string default_value;  // "" with required = true: must be given
  std::string description;
  bool required = false;
  ParamKind kind = ParamKind::text;
  Range range;                       // integer and real
  std::vector<ParamChoice> choices;  // choice
  // For the topic parameter of a port (port_params): what a graph checker needs to know.
  std::string port_direction;  // "in" or "out"; "" for a plain parameter
  std::string port_type;       // topic type, e.g. "SampleBlock"; "$<param>" = named by that parameter
};

/// Why `value` does not suit `spec` ("is not an integer", "is outside [1, 256]", "is not one of
/// iox, dds"), or "" if it does. The one rule, used by Params::parse and by the graph checker.
std::string value_problem(const ParamSpec& spec, std::string_view value);

/// The four parameters of a port named `prefix`: the topic, and prefix.transport, prefix.depth,
/// prefix.overflow (see PortConfig). direction "in"/"out" and type describe the port to tools.
std::vector<ParamSpec> port_params(std::string_view prefix, std::string_view default_topic,
                                   std::string_view description, std::string_view direction = "",
                                   std::string_view type = "");

/// wait_for_subscribers_s (default 0): how long a stage with one output port "out" waits for a
/// subscriber there before it reports ready; Node::wait_for_subscribers() reads it.
ParamSpec wait_for_subscribers_param();

class Params {
 public:
  /// Parses `key=value` words. Throws Error(Exit::usage) on a malformed word, an unknown key
  /// (naming the known ones), a missing required key or a value its spec refuses (value_problem);
  /// Error(Exit::software) if a declared default is refused by its own spec.
  static Params parse(const std::vector<ParamSpec>& specs, const std::vector<std::string>& words);

  /// Help text: one line per parameter with its default and description, and its choices.
  static std::string help(std::string_view stage, const std::vector<ParamSpec>& specs);
  /// Machine-readable form (`<stage> --describe`), tab-separated, one line per parameter:
  ///   param <key> <default> <required 0|1> <port direction or -> <port type or -> <kind> <range or -> <description>
  /// and after a choice parameter one line per choice:
  ///   choice <key> <name> <description>
  static std::string describe(const std::vector<ParamSpec>& specs);

  bool has(std::string_view key) const noexcept { return values_.find(key) != values_.end(); }  // declared
  const std::string& str(std::string_view key) const;
  std::int64_t integer(std::string_view key) const;      // throws Error(usage) if not an integer
  double real(std::string_view key) const;               // throws Error(usage) if not a number
  bool flag(std::string_view key) const;                 // true/false/1/0/yes/no
  PortConfig port(std::string_view prefix) const;        // reads the port_params() of prefix

 private:
  std::map<std::string, std::string, std::less<>> values_;
};

}  // namespace myoflow::runtime
