#pragma once
// A horizontal bar chart as a stand-alone SVG, written by hand like cdf_svg.hpp: one group of
// bars per row (e.g. a benchmark), one bar per series (e.g. p50 and p99, or myoflow and
// PyTorch), over a logarithmic x axis in whole decades of µs, each bar labelled with its value.
// The benchmark results folders use it for figures that are one number per case.
// Pure function; it allocates.

#include <string>
#include <vector>

namespace myoflow::plot {

struct BarRow {
  std::string label;
  std::vector<double> us;  // one value per series, in µs; a value that is not > 0 draws no bar
};

std::string bar_svg(const std::string& title, const std::vector<std::string>& series, const std::vector<BarRow>& rows);

}  // namespace myoflow::plot
