// A confusion matrix (confusion.hpp).

#include "myoflow/plot/confusion.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "myoflow/plot/svg.hpp"

namespace myoflow::plot {

namespace {

// White to the palette's blue (#0072B2) by share in [0, 1].
std::string shade(double share) {
  const auto mix = [&](int to) { return static_cast<int>(std::lround(255 + (to - 255) * std::clamp(share, 0.0, 1.0))); };
  return fmt::format("#{:02x}{:02x}{:02x}", mix(0x00), mix(0x72), mix(0xB2));
}

}  // namespace

std::string confusion_svg(const std::string& title, const std::vector<std::string>& classes,
                          const std::vector<std::uint64_t>& counts) {
  const std::size_t k = classes.size();
  const double cell = k > 12 ? 30 : 40, left = 120, top = 70;
  const double side = cell * static_cast<double>(k);
  const double scale_x = left + side + 70, width = scale_x + 120, height = top + side + 60;
  std::string out = svg::open(width, height, title);
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">predicted gesture</text>\n", left + side / 2,
                     top - 30);
  out += fmt::format("<text transform=\"translate(18,{:.1f}) rotate(-90)\" text-anchor=\"middle\">true gesture</text>\n",
                     top + side / 2);
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\" text-anchor=\"middle\">windows</text>\n",
                     left + side + 30, top - 8);
  for (std::size_t t = 0; t < k; ++t) {
    std::uint64_t row = 0;
    for (std::size_t p = 0; p < k && t * k + p < counts.size(); ++p) row += counts[t * k + p];
    const double y = top + cell * static_cast<double>(t);
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", left - 6, y + cell / 2 + 4,
                       svg::escape(classes[t]));
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\" text-anchor=\"middle\">{}</text>\n",
                       left + side + 30, y + cell / 2 + 4, row);
    for (std::size_t p = 0; p < k; ++p) {
      const std::uint64_t c = t * k + p < counts.size() ? counts[t * k + p] : 0;
      const double share = row > 0 ? static_cast<double>(c) / static_cast<double>(row) : 0;
      const double x = left + cell * static_cast<double>(p);
      out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{}\" height=\"{}\" fill=\"{}\" stroke=\"#ddd\">"
                         "<title>true {}, predicted {}: {} windows ({:.1f} %)</title></rect>\n",
                         x, y, cell, cell, shade(share), svg::escape(classes[t]), svg::escape(classes[p]), c, 100 * share);
      if (c > 0)
        out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\" text-anchor=\"middle\" fill=\"{}\">{:.0f}</text>\n",
                           x + cell / 2, y + cell / 2 + 4, share > 0.55 ? "white" : "#222", 100 * share);
    }
  }
  for (std::size_t p = 0; p < k; ++p)
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n",
                       left + cell * (static_cast<double>(p) + 0.5), top - 8, svg::escape(classes[p]));
  // The colour scale: share of the true class's windows.
  for (int i = 0; i < 10; ++i)
    out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"16\" height=\"{:.1f}\" fill=\"{}\"/>\n", scale_x,
                       top + side - side * (i + 1) / 10.0, side / 10 + 0.5, shade((i + 0.5) / 10.0));
  for (int i = 0; i <= 10; i += 5)
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\">{} %</text>\n", scale_x + 22,
                       top + side - side * i / 10.0 + 4, 10 * i);
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\">cell: % of the row</text>\n", scale_x - 10,
                     top + side + 20);
  out += fmt::format("<text x=\"10\" y=\"{:.1f}\" font-size=\"10\" fill=\"#555\">each row: the windows of one true gesture; "
                     "the diagonal is what was recognised</text>\n",
                     height - 12);
  out += "</svg>\n";
  return out;
}

}  // namespace myoflow::plot
