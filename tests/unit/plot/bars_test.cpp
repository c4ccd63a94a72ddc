#include "myoflow/plot/bars.hpp"

#include <doctest/doctest.h>

#include "../support/occurrences.hpp"

using namespace myoflow;

TEST_SUITE("plot.bars") {

TEST_CASE("a bar chart draws one bar per row and series with a value, labelled, over whole decades") {
  const auto svg = plot::bar_svg("compute <per call>", {"p50", "p99"},
                                 {{"filter & block", {0.6, 2.5}}, {"tsd", {33.7, 0.0}}, {"sampen", {155.0, 900.0}}});
  CHECK(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0) == 0);
  CHECK(svg.find("</svg>") != std::string::npos);
  CHECK(test::occurrences(svg, "<rect x=") == 2 + 5);  // two legend keys, five bars (tsd's p99 of 0 draws none)
  CHECK(svg.find("compute &lt;per call&gt;") != std::string::npos);
  CHECK(svg.find("filter &amp; block") != std::string::npos);
  CHECK(svg.find(">0.1 µs<") != std::string::npos);  // 0.6 µs -> from the 0.1 µs decade
  CHECK(svg.find(">1 ms<") != std::string::npos);    // 900 µs -> to 1 ms
  CHECK(svg.find(">33.7 µs<") != std::string::npos);
  CHECK(svg.find(">900 µs<") != std::string::npos);
}

TEST_CASE("a bar chart of no values is still a valid document") {
  const auto svg = plot::bar_svg("empty", {"p50"}, {{"nothing", {0.0}}});
  CHECK(svg.find("</svg>") != std::string::npos);
  CHECK(test::occurrences(svg, "<rect x=") == 1);  // the legend key only
}

}
