#pragma once
// Stage parameters: `key=value` words on the command line, the same words a graph file's node
// parameters and its command-line overrides become. Each stage declares its parameters once
// (key, default, description); anything undeclared is refused with the list of what is known.

#include <cstdint>
#include <map>
#include <utility>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/runtime/transport.hpp"

namespace myoflow::runtime {

struct ParamSpec {
  ParamSpec(std::string k, std::string def, std::string desc, bool req = false)
      : key(std::move(k)), default_value(std::move(def)), description(std::move(desc)), required(req) {}
  std::string key;
  std::string default_value;  // "" with required = true: must be given
  std::string description;
  bool required = false;
  // For the topic parameter of a port (port_params): what a graph checker needs to know.
  std::string port_direction;  // "in" or "out"; "" for a plain parameter
  std::string port_type;       // topic type, e.g. "SampleBlock"; "$<param>" = named by that parameter
};

/// The four parameters of a port named `prefix`: the topic, and prefix.transport, prefix.depth,
/// prefix.overflow (see PortConfig). direction "in"/"out" and type describe the port to tools.
std::vector<ParamSpec> port_params(std::string_view prefix, std::string_view default_topic,
                                   std::string_view description, std::string_view direction = "",
                                   std::string_view type = "");

class Params {
 public:
  /// Parses `key=value` words. Throws Error(Exit::usage) on a malformed word, an unknown key
  /// (naming the known ones) or a missing required key.
  static Params parse(const std::vector<ParamSpec>& specs, const std::vector<std::string>& words);

  /// Help text: one line per parameter with its default and description.
  static std::string help(std::string_view stage, const std::vector<ParamSpec>& specs);
  /// Machine-readable form (`<stage> --describe`), one line per parameter, tab-separated:
  ///   param <key> <default> <required 0|1> <port direction or -> <port type or -> <description>
  static std::string describe(const std::vector<ParamSpec>& specs);

  const std::string& str(std::string_view key) const;
  std::int64_t integer(std::string_view key) const;      // throws Error(usage) if not an integer
  double real(std::string_view key) const;               // throws Error(usage) if not a number
  bool flag(std::string_view key) const;                 // true/false/1/0/yes/no
  PortConfig port(std::string_view prefix) const;        // reads the port_params() of prefix

 private:
  std::map<std::string, std::string, std::less<>> values_;
};

}  // namespace myoflow::runtime
