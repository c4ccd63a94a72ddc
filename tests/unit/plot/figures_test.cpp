// The figures of `myoflow eval`: lines over days, signed columns, confusion matrices.

#include <doctest/doctest.h>

#include <cmath>
#include <regex>

#include "../support/occurrences.hpp"

#include "myoflow/plot/columns.hpp"
#include "myoflow/plot/confusion.hpp"
#include "myoflow/plot/lines.hpp"
#include "myoflow/plot/svg.hpp"

using namespace myoflow;

TEST_SUITE("plot.figures") {

TEST_CASE("linear ticks are steps of 1, 2 or 5 that cover the range, zero exactly") {
  const auto t = plot::svg::linear_ticks(-3.2, 17.9);
  CHECK(t.front() <= -3.2);
  CHECK(t.back() >= 17.9);
  CHECK(t[1] - t[0] == doctest::Approx(5));
  CHECK(std::count(t.begin(), t.end(), 0.0) == 1);
  const auto one = plot::svg::linear_ticks(42, 42);  // a flat series still gets an axis
  CHECK(one.front() < 42);
  CHECK(one.back() > 42);
  CHECK(plot::svg::tick_label(0.25, 0.05) == "0.25");
  CHECK(plot::svg::tick_label(40, 10) == "40");
}

TEST_CASE("a line chart has a marker per finite value, a path per series, axes with units and a legend") {
  const auto svg = plot::line_svg("accuracy <per day>", "day", {"day 2", "day 3", "day 4"}, "test accuracy (%)",
                                  {{"none", {50, 55, 60}, true}, {"scadann & co", {70, NAN, 75}, false}});
  CHECK(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0) == 0);
  CHECK(svg.find("</svg>") != std::string::npos);
  CHECK(test::occurrences(svg, "<circle") == 5);  // the NaN draws none
  CHECK(test::occurrences(svg, "<path") == 2);
  CHECK(svg.find("accuracy &lt;per day&gt;") != std::string::npos);
  CHECK(svg.find("scadann &amp; co") != std::string::npos);
  CHECK(svg.find(">test accuracy (%)<") != std::string::npos);
  CHECK(svg.find(">day 3<") != std::string::npos);
  CHECK(svg.find("stroke-dasharray") != std::string::npos);  // the reference is dashed
  // The NaN breaks scadann's line into two pieces.
  CHECK(std::regex_search(svg, std::regex("d=\"M[0-9.,]+ M[0-9.,]+\"")));
}

TEST_CASE("columns go up for a gain and down for a loss, from the zero line") {
  const auto svg = plot::column_svg("gain", "subject", {"subject 1", "subject 2"}, "points", {{"scadann", {4.0, -2.0}}});
  const std::regex bar("<rect x=\"[0-9.]+\" y=\"([0-9.]+)\" width=\"[0-9.]+\" height=\"([0-9.]+)\" fill=\"#[0-9A-Fa-f]+\"><title>");
  std::vector<std::pair<double, double>> bars;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), bar); it != std::sregex_iterator(); ++it)
    bars.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  REQUIRE(bars.size() == 2);
  // The gain ends where the loss starts (the zero line), and is twice as tall.
  CHECK(bars[0].first + bars[0].second == doctest::Approx(bars[1].first).epsilon(0.01));
  CHECK(bars[0].second == doctest::Approx(2 * bars[1].second).epsilon(0.02));
  CHECK(svg.find(">points<") != std::string::npos);
  CHECK(svg.find(">scadann<") != std::string::npos);
}

TEST_CASE("a confusion matrix labels each cell with its share of the true class") {
  // True 0: 3 right, 1 as class 1; true 1: all 2 right.
  const auto svg = plot::confusion_svg("cm", {"0", "1"}, {3, 1, 0, 2});
  CHECK(test::occurrences(svg, "<title>true ") == 4);
  CHECK(svg.find("true 0, predicted 0: 3 windows (75.0 %)") != std::string::npos);
  CHECK(svg.find("true 0, predicted 1: 1 windows (25.0 %)") != std::string::npos);
  CHECK(svg.find("true 1, predicted 1: 2 windows (100.0 %)") != std::string::npos);
  CHECK(svg.find(">predicted gesture<") != std::string::npos);
  CHECK(svg.find(">true gesture<") != std::string::npos);
  CHECK(svg.find(">100 %<") != std::string::npos);  // the colour scale
}

}
