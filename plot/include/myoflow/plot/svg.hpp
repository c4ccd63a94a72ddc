#pragma once
// What every figure of myoflow::plot shares: one palette, text escaping, the document frame,
// and "nice" ticks for a linear axis. Pure functions; they allocate.

#include <array>
#include <string>
#include <vector>

namespace myoflow::plot::svg {

// Colour-blind-safe first (Okabe-Ito), then a few more.
inline constexpr std::array<const char*, 10> palette = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00",
                                                        "#56B4E9", "#000000", "#8C564B", "#7F7F7F", "#BCBD22"};

inline const char* colour(int index) { return palette[static_cast<std::size_t>(index < 0 ? -index : index) % palette.size()]; }

std::string escape(const std::string& s);

/// The opening of a stand-alone SVG document of width x height px: white background, the title
/// in bold at the top left. Close it with "</svg>\n".
std::string open(double width, double height, const std::string& title);

/// Tick values for a linear axis covering [lo, hi]: about `target` steps of 1, 2 or 5 x 10^k,
/// the first at or below lo, the last at or above hi. lo == hi gets a unit-wide axis.
std::vector<double> linear_ticks(double lo, double hi, int target = 5);

/// A tick's label: as few decimals as the step needs.
std::string tick_label(double value, double step);

}  // namespace myoflow::plot::svg
