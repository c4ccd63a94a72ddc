#pragma once
// A confusion matrix as a stand-alone SVG: a row per true class, a column per predicted one,
// each cell shaded by its share of the row (the true class's windows) and labelled with it in
// percent; the row's window count at its right, and a colour scale. Pure function; it allocates.

#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::plot {

/// counts: classes.size() x classes.size(), row-major, [true * k + predicted].
std::string confusion_svg(const std::string& title, const std::vector<std::string>& classes,
                          const std::vector<std::uint64_t>& counts);

}  // namespace myoflow::plot
