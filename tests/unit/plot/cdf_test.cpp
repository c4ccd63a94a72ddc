#include "myoflow/plot/cdf.hpp"

#include <doctest/doctest.h>

#include "../support/occurrences.hpp"

#include <numeric>

using namespace myoflow;

namespace {
std::vector<std::int64_t> range_ns(std::int64_t from, std::int64_t to, std::int64_t step) {
  std::vector<std::int64_t> v;
  for (std::int64_t x = from; x <= to; x += step) v.push_back(x);
  return v;
}
}  // namespace

TEST_SUITE("plot.cdf") {

TEST_CASE("the x axis spans whole decades of µs and is logarithmic") {
  plot::CdfPanel p{"compute", {{"a", range_ns(2'500, 40'000, 500), 0, false}, {"b", {0, 700'000}, 1, true}}};
  const auto axis = plot::log_axis({p});
  CHECK(axis.first_decade == 0);  // 2.5 µs -> from 1 µs
  CHECK(axis.last_decade == 3);   // 700 µs -> to 1 ms
  // Equal ratios are equal distances: 1 -> 10 µs as wide as 10 -> 100 µs.
  const double x1 = axis.x(1, 0, 300), x10 = axis.x(10, 0, 300), x100 = axis.x(100, 0, 300);
  CHECK(x1 == doctest::Approx(0));
  CHECK(x10 - x1 == doctest::Approx(100));
  CHECK(x100 - x10 == doctest::Approx(100));
  CHECK(axis.x(0, 0, 300) == doctest::Approx(0));      // 0 ns sits at the left edge
  CHECK(axis.x(1e9, 0, 300) == doctest::Approx(300));  // beyond the axis: the right edge
  CHECK(plot::decade_label(0) == "1 µs");
  CHECK(plot::decade_label(2) == "100 µs");
  CHECK(plot::decade_label(3) == "1 ms");
  CHECK(plot::decade_label(5) == "100 ms");
  CHECK(plot::decade_label(6) == "1 s");
  CHECK(plot::decade_label(-1) == "0.1 µs");
}

TEST_CASE("an SVG document with a curve and a legend entry per series, dashed where asked") {
  std::vector<std::int64_t> many(100'000);
  std::iota(many.begin(), many.end(), 1'000);
  plot::CdfPanel compute{"compute per stage", {{"filter", range_ns(1'000, 9'000, 10), 0, false},
                                               {"filter (stress)", range_ns(1'500, 12'000, 10), 0, true}}};
  plot::CdfPanel hops{"hops & end to end", {{"ingest -> filter", many, 1, false}}};
  const std::string svg = plot::cdf_svg("latency <graph>", {compute, hops});
  CHECK(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0) == 0);
  CHECK(svg.find("</svg>\n") == svg.size() - 7);
  CHECK(test::occurrences(svg, "<path ") == 3);
  CHECK(test::occurrences(svg, "<g class=\"panel\">") == 2);
  CHECK(test::occurrences(svg, "stroke-dasharray=\"6,3\"") == 2);  // the dashed curve and its legend sample
  CHECK(svg.find("latency &lt;graph&gt;") != std::string::npos);  // text is escaped
  CHECK(svg.find("ingest -&gt; filter (100000)") != std::string::npos);
  CHECK(svg.find("1 µs") != std::string::npos);
  CHECK(svg.find("100 µs") != std::string::npos);
  // 100,000 values are drawn with at most a few points per pixel column, not one per value.
  const auto start = svg.find("<path d=\"M", svg.find("hops &amp; end to end"));
  const auto end = svg.find('"', start + 9);
  CHECK(test::occurrences(svg.substr(start, end - start), " L") < 2'000);
}

TEST_CASE("the step CDF climbs from 0 to 1 over the plot") {
  plot::CdfPanel p{"one", {{"x", {10'000, 20'000}, 0, false}}};
  const std::string svg = plot::cdf_svg("t", {p});
  const auto start = svg.find("<path d=\"M") + 10;
  const std::string d = svg.substr(start, svg.find('"', start) - start);
  // Plot top is 36 + 28 = 64 px, height 250: y = 314 at fraction 0, 64 at fraction 1.
  CHECK(d.find(",314.0") != std::string::npos);
  CHECK(d.find(",189.0") != std::string::npos);  // fraction 0.5 after the first value
  CHECK(d.substr(d.size() - 5) == ",64.0");        // ends at fraction 1
}

}  // TEST_SUITE
