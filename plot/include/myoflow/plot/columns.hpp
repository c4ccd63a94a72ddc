#pragma once
// Grouped vertical columns over categories (e.g. the gain of each method over no calibration,
// per subject) as a stand-alone SVG: a column per series in each category, from zero up or
// down (values may be negative), a linear y axis with its unit through zero, and a legend.
// Pure function; it allocates.

#include <string>
#include <vector>

namespace myoflow::plot {

struct ColumnSeries {
  std::string label;
  std::vector<double> values;  // one per category; a value that is not finite draws nothing
  int colour = -1;        // index into the palette; -1: the series' own index
};

std::string column_svg(const std::string& title, const std::string& x_label, const std::vector<std::string>& categories,
                       const std::string& y_label, const std::vector<ColumnSeries>& series);

}  // namespace myoflow::plot
