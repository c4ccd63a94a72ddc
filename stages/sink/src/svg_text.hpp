#pragma once
// What the hand-written SVG plots share: text escaping and one palette.

#include <array>
#include <string>

namespace myoflow::sink::svg {

// Colour-blind-safe first (Okabe-Ito), then a few more.
inline constexpr std::array<const char*, 10> palette = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00",
                                                        "#56B4E9", "#000000", "#8C564B", "#7F7F7F", "#BCBD22"};

inline const char* colour(int index) { return palette[static_cast<std::size_t>(index < 0 ? -index : index) % palette.size()]; }

inline std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace myoflow::sink::svg
