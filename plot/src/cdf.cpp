#include "myoflow/plot/cdf.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "myoflow/plot/svg.hpp"

namespace myoflow::plot {
namespace {

using svg::escape;

// Layout, in px.
constexpr double width = 980, margin_left = 70, plot_width = 560, legend_left = margin_left + plot_width + 30;
constexpr double title_height = 36, panel_height = 330, panel_gap = 30, plot_top = 28, plot_height = 250;

std::string curve_path(const CdfCurve& c, const LogAxis& axis, double top) {
  const auto& v = c.sorted_ns;
  const double n = static_cast<double>(v.size());
  auto y_of = [&](double fraction) { return top + plot_height * (1.0 - fraction); };
  std::string d;
  double last_x = -1e9, last_y = -1e9;
  auto point = [&](double x, double y, bool force) {
    if (!force && std::abs(x - last_x) < 0.5 && std::abs(y - last_y) < 0.5) return;
    d += fmt::format("{}{:.1f},{:.1f}", d.empty() ? "M" : " L", x, y);
    last_x = x;
    last_y = y;
  };
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double x = axis.x(static_cast<double>(v[i]) / 1e3, margin_left, plot_width);
    const bool last = i + 1 == v.size();
    point(x, y_of(static_cast<double>(i) / n), i == 0);    // the step up at this value
    point(x, y_of(static_cast<double>(i + 1) / n), last);  // to the fraction at or below it
  }
  return d;
}

}  // namespace

double LogAxis::x(double us, double left, double plot_w) const noexcept {
  const double lo = static_cast<double>(first_decade), hi = static_cast<double>(last_decade);
  const double l = us > 0 ? std::log10(us) : lo;
  return left + plot_w * (std::clamp(l, lo, hi) - lo) / (hi - lo);
}

LogAxis log_axis(const std::vector<CdfPanel>& panels) noexcept {
  std::int64_t lo = 0, hi = 0;
  bool any = false;
  for (const auto& p : panels)
    for (const auto& c : p.curves)
      for (const auto v : c.sorted_ns) {
        if (v <= 0) continue;
        lo = any ? std::min(lo, v) : v;
        hi = any ? std::max(hi, v) : v;
        any = true;
      }
  LogAxis a;
  if (!any) return a;
  a.first_decade = std::max(-1, static_cast<int>(std::floor(std::log10(static_cast<double>(lo) / 1e3))));
  a.last_decade = static_cast<int>(std::ceil(std::log10(static_cast<double>(hi) / 1e3)));
  if (a.last_decade <= a.first_decade) a.last_decade = a.first_decade + 1;
  return a;
}

std::string decade_label(int decade) {
  if (decade < 0) return "0.1 µs";
  static constexpr std::array<const char*, 3> units = {"µs", "ms", "s"};
  const int unit = std::min(decade / 3, 2);
  const int power = decade - 3 * unit;
  return fmt::format("{} {}", static_cast<long long>(std::llround(std::pow(10.0, power))), units[unit]);
}

std::string decade_grid(const LogAxis& axis, double left, double plot_w, double top, double bottom) {
  std::string out;
  for (int d = axis.first_decade; d <= axis.last_decade; ++d) {
    const double x = axis.x(std::pow(10.0, d), left, plot_w);
    out += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#bbbbbb\"/>\n"
                       "<text x=\"{0:.1f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4}</text>\n",
                       x, top, bottom, bottom + 16, decade_label(d));
    if (d == axis.last_decade) break;
    for (const double m : {2.0, 5.0}) {
      const double xm = axis.x(m * std::pow(10.0, d), left, plot_w);
      out += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#eeeeee\"/>\n", xm,
                         top, bottom);
    }
  }
  return out;
}

std::string cdf_svg(const std::string& title, const std::vector<CdfPanel>& panels) {
  const LogAxis axis = log_axis(panels);
  const double height = title_height + static_cast<double>(panels.size()) * (panel_height + panel_gap);
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"{2}\" y=\"22\" font-size=\"15\" font-weight=\"bold\">{3}</text>\n",
      width, height, margin_left, escape(title));
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const CdfPanel& panel = panels[p];
    const double base = title_height + static_cast<double>(p) * (panel_height + panel_gap);
    const double top = base + plot_top, bottom = top + plot_height;
    out += fmt::format("<g class=\"panel\">\n<text x=\"{}\" y=\"{:.1f}\" font-weight=\"bold\">{}</text>\n", margin_left,
                       base + 16, escape(panel.title));
    // Grid: decades (and 2x, 5x between them) on x, guide fractions on y.
    out += decade_grid(axis, margin_left, plot_width, top, bottom);
    for (const double f : {0.0, 0.5, 0.9, 0.99, 1.0}) {
      const double y = top + plot_height * (1.0 - f);
      // 0.99 sits 2.5 px below 1: its label goes inside the plot, at the right, below its line.
      const bool tail = f == 0.99;
      out += fmt::format("<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#{3}\"{4}/>\n"
                         "<text x=\"{5}\" y=\"{6:.1f}\" text-anchor=\"end\"{7}>{8}</text>\n",
                         margin_left, y, margin_left + plot_width, f == 0.0 || f == 1.0 ? "bbbbbb" : "dddddd",
                         tail ? " stroke-dasharray=\"2,2\"" : "", tail ? margin_left + plot_width - 4 : margin_left - 6,
                         tail ? y + 13 : y + 4, tail ? " fill=\"#888888\" font-size=\"10\"" : "", f);
    }
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">latency (log scale)</text>\n",
                       margin_left + plot_width / 2, bottom + 34);
    out += fmt::format("<text transform=\"translate({:.1f},{:.1f}) rotate(-90)\" text-anchor=\"middle\">fraction of "
                       "messages at or below</text>\n",
                       margin_left - 44, top + plot_height / 2);
    for (std::size_t i = 0; i < panel.curves.size(); ++i) {
      const CdfCurve& c = panel.curves[i];
      const char* colour = svg::colour(c.colour);
      const char* dash = c.dashed ? " stroke-dasharray=\"6,3\"" : "";
      if (!c.sorted_ns.empty())
        out += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"{}><title>{}</title></path>\n",
                           curve_path(c, axis, top), colour, dash, escape(c.label));
      const double y = top + 8 + 17 * static_cast<double>(i);
      out += fmt::format("<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"{3}\" stroke-width=\"2\"{4}/>\n"
                         "<text x=\"{5}\" y=\"{6:.1f}\">{7} ({8})</text>\n",
                         legend_left, y, legend_left + 28, colour, dash, legend_left + 34, y + 4, escape(c.label),
                         c.sorted_ns.size());
    }
    out += "</g>\n";
  }
  out += "</svg>\n";
  return out;
}

}  // namespace myoflow::plot
