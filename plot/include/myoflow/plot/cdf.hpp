#pragma once
// A latency CDF plot as a stand-alone SVG, written by hand (no plotting library): one or more
// panels stacked vertically, each a step CDF per curve — fraction of messages at or below a
// latency — over a logarithmic x axis in µs (whole decades, labelled 1 µs, 10 µs, ... 1 s) and a
// linear y axis from 0 to 1 with guide lines at 0.5, 0.9 and 0.99. Curves carry a label shown in
// the panel's legend; a dashed curve is the same series of a second run (e.g. under load).
// Durations at or below the axis' first decade (e.g. 0 ns) are drawn at its left edge.
//
// Points closer than half a pixel to the previous one are dropped, so a curve of 100,000 values
// stays a few hundred points; the staircase of the last value is always drawn.
// Pure functions; they allocate.

#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::plot {

struct CdfCurve {
  std::string label;
  std::vector<std::int64_t> sorted_ns;  // ascending
  int colour = 0;                       // index into a fixed palette of 10 colours (wraps)
  bool dashed = false;
};

struct CdfPanel {
  std::string title;
  std::vector<CdfCurve> curves;
};

/// Whole decades of µs covering every value of every curve (at least one decade, at least 0.1 µs).
struct LogAxis {
  int first_decade = 0;  // 10^first_decade µs at the left edge
  int last_decade = 1;   // 10^last_decade µs at the right edge
  /// x in [left, left + width] for a latency of `us` µs, clamped to the axis.
  double x(double us, double left, double width) const noexcept;
};
LogAxis log_axis(const std::vector<CdfPanel>& panels) noexcept;

/// "1 µs", "10 µs", "100 µs", "1 ms", "10 ms", "100 ms", "1 s", ...; "0.1 µs" below.
std::string decade_label(int decade);

/// The vertical grid of a log axis from top to bottom: a labelled line per decade, faint ones at
/// 2x and 5x between them (the plots of cdf_svg and bar_svg share it).
std::string decade_grid(const LogAxis& axis, double left, double width, double top, double bottom);

/// The whole SVG document; every panel shares one x axis.
std::string cdf_svg(const std::string& title, const std::vector<CdfPanel>& panels);

}  // namespace myoflow::plot
