// Lines over categories (lines.hpp).

#include "myoflow/plot/lines.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "myoflow/plot/svg.hpp"

namespace myoflow::plot {

namespace {
constexpr double left = 70, plot_width = 560, legend_x = left + plot_width + 24, width = legend_x + 190;
constexpr double top = 44, plot_height = 300, bottom = top + plot_height;
}  // namespace

std::string line_svg(const std::string& title, const std::string& x_label, const std::vector<std::string>& categories,
                     const std::string& y_label, const std::vector<LineSeries>& series) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& s : series)
    for (const double v : s.y)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  const std::vector<double> ticks = svg::linear_ticks(std::isfinite(lo) ? lo : 0, std::isfinite(hi) ? hi : 1);
  const double y0 = ticks.front(), y1 = ticks.back(), step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  const auto y_of = [&](double v) { return bottom - plot_height * (v - y0) / (y1 - y0); };
  const double n = static_cast<double>(std::max<std::size_t>(categories.size(), 1));
  const auto x_of = [&](std::size_t i) { return left + plot_width * (static_cast<double>(i) + 0.5) / n; };
  const double height = std::max(bottom + 56, top + 22 * static_cast<double>(series.size()) + 10);

  std::string out = svg::open(width, height, title);
  for (const double t : ticks)
    out += fmt::format("<line x1=\"{0:.1f}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"#e3e3e3\"/>\n"
                       "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
                       left, left + plot_width, y_of(t), left - 6, y_of(t) + 4, svg::tick_label(t, step));
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999\"/>\n", left, top,
                     plot_width, plot_height);
  for (std::size_t i = 0; i < categories.size(); ++i)
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", x_of(i), bottom + 18,
                       svg::escape(categories[i]));
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", left + plot_width / 2,
                     bottom + 42, svg::escape(x_label));
  out += fmt::format("<text transform=\"translate(18,{:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     top + plot_height / 2, svg::escape(y_label));
  for (std::size_t s = 0; s < series.size(); ++s) {
    const char* c = svg::colour(series[s].colour >= 0 ? series[s].colour : static_cast<int>(s));
    const std::string dash = series[s].dashed ? " stroke-dasharray=\"6 4\"" : "";
    std::string path;
    for (std::size_t i = 0; i < series[s].y.size() && i < categories.size(); ++i) {
      const double v = series[s].y[i];
      if (!std::isfinite(v)) {
        path += " ";  // a gap: the next point starts a new piece
        continue;
      }
      path += fmt::format("{}{:.1f},{:.1f}", path.empty() || path.back() == ' ' ? "M" : " L", x_of(i), y_of(v));
      out += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3.5\" fill=\"{}\"><title>{}, {}: {}</title></circle>\n",
                         x_of(i), y_of(v), c, svg::escape(series[s].label), svg::escape(categories[i]),
                         svg::tick_label(v, step / 100));
    }
    if (!path.empty())
      out += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\"{}/>\n", path, c, dash);
    const double ly = top + 8 + 22 * static_cast<double>(s);
    out += fmt::format("<line x1=\"{0:.1f}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"{3}\" stroke-width=\"2\"{4}/>\n"
                       "<text x=\"{5:.1f}\" y=\"{6:.1f}\">{7}</text>\n",
                       legend_x, legend_x + 26, ly, c, dash, legend_x + 32, ly + 4, svg::escape(series[s].label));
  }
  out += "</svg>\n";
  return out;
}

}  // namespace myoflow::plot
