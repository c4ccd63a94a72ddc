#pragma once
// Small text rules shared by every parser of our own parameters and files, so that a list means
// the same everywhere.

#include <string>
#include <string_view>
#include <vector>

namespace myoflow::runtime {

/// The non-empty items of a separated list: "a,,b," gives {"a", "b"}; no trimming.
std::vector<std::string> split_list(std::string_view text, char sep = ',');

}  // namespace myoflow::runtime
