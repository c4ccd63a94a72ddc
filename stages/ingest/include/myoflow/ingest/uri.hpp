#pragma once
// Source URIs: the strings that select a source in a graph file and on the command line.
//
//   uri    = scheme ":" [path] ["?" query]        e.g.  3dc:../shared/data/3dc-dataset?participant=1&split=train
//   query  = param *("&" param)                   param = key "=" value
//   list   = item *("," item)                     item  = integer | integer "-" integer (inclusive)
//
// The scheme is everything before the first ':'; the path runs to the first '?'. In the path and
// in values, %XX is a byte in hex (write %3F for '?', %26 for '&', %25 for '%'); nothing else is
// special, so paths keep their spaces and colons. Keys are case-sensitive and may appear once.
// A list keeps the order written ("3,1" is 3 then 1); "0-3" is 0,1,2,3; a descending range
// ("3-0") and a repeated item are refused. Which keys each scheme takes: source.hpp.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace myoflow::ingest {

struct Uri {
  std::string text;    // as given, for messages
  std::string scheme;  // "3dc", "csv", ...
  std::string path;    // percent-decoded; may be empty
  std::vector<std::pair<std::string, std::string>> params;  // in the order written, keys unique

  /// The value of key, or nullptr when absent.
  const std::string* find(std::string_view key) const noexcept;
};

/// Splits a URI. Throws Error(Exit::usage) naming the URI on a missing scheme, an empty or
/// repeated key, a parameter without '=', or a malformed %XX.
Uri parse_uri(std::string_view text);

/// Parses a list such as "0-3,5,7-9" into 0,1,2,3,5,7,8,9. `what` names the key in messages.
/// Throws Error(Exit::usage) on anything else, a descending range or a repeated item.
std::vector<std::int64_t> parse_index_list(std::string_view text, std::string_view what);

}  // namespace myoflow::ingest
