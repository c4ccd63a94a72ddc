#pragma once
// How often a piece of text occurs in a document (the figure tests count SVG elements with it).

#include <cstddef>
#include <string>

namespace myoflow::test {

inline std::size_t occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace myoflow::test
