// Grouped signed columns (columns.hpp).

#include "myoflow/plot/columns.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "myoflow/plot/svg.hpp"

namespace myoflow::plot {

namespace {
constexpr double left = 70, plot_width = 560, legend_x = left + plot_width + 24, width = legend_x + 190;
constexpr double top = 44, plot_height = 300, bottom = top + plot_height;
}  // namespace

std::string column_svg(const std::string& title, const std::string& x_label, const std::vector<std::string>& categories,
                       const std::string& y_label, const std::vector<ColumnSeries>& series) {
  double lo = 0, hi = 0;  // zero is always on the axis
  for (const auto& s : series)
    for (const double v : s.values)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  const std::vector<double> ticks = svg::linear_ticks(lo, hi);
  const double y0 = ticks.front(), y1 = ticks.back(), step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  const auto y_of = [&](double v) { return bottom - plot_height * (v - y0) / (y1 - y0); };
  const double n = static_cast<double>(std::max<std::size_t>(categories.size(), 1));
  const double group = plot_width / n;
  const double bar = std::min(28.0, 0.8 * group / static_cast<double>(std::max<std::size_t>(series.size(), 1)));
  const double height = std::max(bottom + 56, top + 22 * static_cast<double>(series.size()) + 10);

  std::string out = svg::open(width, height, title);
  for (const double t : ticks)
    out += fmt::format("<line x1=\"{0:.1f}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"{6}\"/>\n"
                       "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
                       left, left + plot_width, y_of(t), left - 6, y_of(t) + 4, svg::tick_label(t, step),
                       t == 0 ? "#555" : "#e3e3e3");
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999\"/>\n", left, top,
                     plot_width, plot_height);
  for (std::size_t i = 0; i < categories.size(); ++i) {
    const double g0 = left + group * static_cast<double>(i);
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", g0 + group / 2, bottom + 18,
                       svg::escape(categories[i]));
    const double first = g0 + (group - bar * static_cast<double>(series.size())) / 2;
    for (std::size_t s = 0; s < series.size(); ++s) {
      if (i >= series[s].values.size() || !std::isfinite(series[s].values[i])) continue;
      const double v = series[s].values[i];
      const double ya = y_of(std::max(v, 0.0)), yb = y_of(std::min(v, 0.0));
      out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\">"
                         "<title>{}, {}: {}</title></rect>\n",
                         first + bar * static_cast<double>(s), ya, bar - 2, std::max(0.5, yb - ya),
                         svg::colour(series[s].colour >= 0 ? series[s].colour : static_cast<int>(s)), svg::escape(series[s].label), svg::escape(categories[i]),
                         svg::tick_label(v, step / 100));
    }
  }
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", left + plot_width / 2,
                     bottom + 42, svg::escape(x_label));
  out += fmt::format("<text transform=\"translate(18,{:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     top + plot_height / 2, svg::escape(y_label));
  for (std::size_t s = 0; s < series.size(); ++s) {
    const double ly = top + 8 + 22 * static_cast<double>(s);
    out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"14\" height=\"10\" fill=\"{}\"/>\n"
                       "<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n",
                       legend_x, ly - 5, svg::colour(series[s].colour >= 0 ? series[s].colour : static_cast<int>(s)), legend_x + 20, ly + 4,
                       svg::escape(series[s].label));
  }
  out += "</svg>\n";
  return out;
}

}  // namespace myoflow::plot
