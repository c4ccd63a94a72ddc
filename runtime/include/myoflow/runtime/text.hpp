#pragma once
// Small text rules shared by every parser of our own parameters and files, so that a list means
// the same everywhere.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace myoflow::runtime {

/// The non-empty items of a separated list: "a,,b," gives {"a", "b"}; no trimming.
std::vector<std::string> split_list(std::string_view text, char sep = ',');

/// s as a JSON string, quotes included: '"' and '\\' escaped, \n and \t as such, other control
/// characters as \u00XX; other bytes (UTF-8 among them) as they are.
std::string json_quote(std::string_view s);

/// A time as UTC in ISO 8601, "2026-12-24T03:50:12Z"; with decimals (1..9), that many digits of
/// the second: "2026-12-24T03:50:12.123456Z" for 6.
std::string utc_iso8601(std::int64_t unix_ns, int decimals = 0);
/// The time now, as utc_iso8601 writes it.
std::string utc_now_iso8601(int decimals = 0);

}  // namespace myoflow::runtime
