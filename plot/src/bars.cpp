#include "myoflow/plot/bars.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "myoflow/plot/cdf.hpp"
#include "myoflow/plot/svg.hpp"

namespace myoflow::plot {
namespace {

// Layout, in px.
constexpr double width = 980, label_width = 250, plot_left = label_width + 10, plot_width = 560;
constexpr double title_height = 36, legend_height = 24, bar_height = 12, row_gap = 10, axis_height = 40;

std::string value_label(double us) {
  if (us >= 1e6) return fmt::format("{:.3g} s", us / 1e6);
  if (us >= 1e3) return fmt::format("{:.3g} ms", us / 1e3);
  return fmt::format("{:.3g} µs", us);
}

}  // namespace

std::string bar_svg(const std::string& title, const std::vector<std::string>& series, const std::vector<BarRow>& rows) {
  double lo = 0, hi = 0;
  for (const auto& r : rows)
    for (const double v : r.us)
      if (v > 0 && std::isfinite(v)) {
        lo = lo > 0 ? std::min(lo, v) : v;
        hi = std::max(hi, v);
      }
  LogAxis axis;
  if (hi > 0) {
    axis.first_decade = std::max(-1, static_cast<int>(std::floor(std::log10(lo))));
    axis.last_decade = std::max(axis.first_decade + 1, static_cast<int>(std::ceil(std::log10(hi))));
  }
  const double n_series = static_cast<double>(std::max<std::size_t>(series.size(), 1));
  const double row_height = n_series * bar_height + row_gap;
  const double top = title_height + legend_height;
  const double bottom = top + static_cast<double>(rows.size()) * row_height;
  const double height = bottom + axis_height;

  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"10\" y=\"22\" font-size=\"15\" font-weight=\"bold\">{2}</text>\n",
      width, height, svg::escape(title));
  for (std::size_t s = 0; s < series.size(); ++s) {
    const double x = plot_left + 150 * static_cast<double>(s);
    out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"14\" height=\"10\" fill=\"{}\"/>\n"
                       "<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n",
                       x, title_height + 2, svg::colour(static_cast<int>(s)), x + 20, title_height + 11,
                       svg::escape(series[s]));
  }
  out += decade_grid(axis, plot_left, plot_width, top, bottom);
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">time (log scale)</text>\n",
                     plot_left + plot_width / 2, bottom + 34);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const double y0 = top + row_gap / 2 + static_cast<double>(r) * row_height;
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", label_width,
                       y0 + n_series * bar_height / 2 + 4, svg::escape(rows[r].label));
    for (std::size_t s = 0; s < rows[r].us.size() && s < series.size(); ++s) {
      const double v = rows[r].us[s];
      if (!(v > 0) || !std::isfinite(v)) continue;
      const double y = y0 + static_cast<double>(s) * bar_height;
      const double w = std::max(1.0, axis.x(v, plot_left, plot_width) - plot_left);
      out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\">"
                         "<title>{}: {}</title></rect>\n"
                         "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\">{}</text>\n",
                         plot_left, y, w, bar_height - 2, svg::colour(static_cast<int>(s)),
                         svg::escape(rows[r].label + ", " + series[s]), value_label(v), plot_left + w + 4,
                         y + bar_height - 3, value_label(v));
    }
  }
  out += "</svg>\n";
  return out;
}

}  // namespace myoflow::plot
