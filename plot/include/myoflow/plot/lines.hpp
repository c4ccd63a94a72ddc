#pragma once
// A line chart over categories (e.g. accuracy per day for each method) as a stand-alone SVG: one
// line with markers per series over a categorical x axis, a linear y axis with its unit, and a
// legend. A dashed series is a reference (a floor or a ceiling); a value that is not finite
// breaks its line. Pure function; it allocates.

#include <string>
#include <vector>

namespace myoflow::plot {

struct LineSeries {
  std::string label;
  std::vector<double> y;  // one per category
  bool dashed = false;
  int colour = -1;        // index into the palette; -1: the series' own index
};

std::string line_svg(const std::string& title, const std::string& x_label, const std::vector<std::string>& categories,
                     const std::string& y_label, const std::vector<LineSeries>& series);

}  // namespace myoflow::plot
