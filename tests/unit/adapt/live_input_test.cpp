#include "myoflow/adapt/live_input.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <doctest/doctest.h>

using namespace myoflow::adapt;

TEST_SUITE("adapt.live_input") {

TEST_CASE("a window with one NaN or Inf among 40 values is not finite") {
  std::vector<float> v(40, 0.25f);
  CHECK(finite_window(v.data(), v.size()));
  v[39] = std::numeric_limits<float>::quiet_NaN();
  CHECK_FALSE(finite_window(v.data(), v.size()));
  v[39] = -std::numeric_limits<float>::infinity();
  CHECK_FALSE(finite_window(v.data(), v.size()));
}

TEST_CASE("a span is refused for an unknown kind, a reversed range, or a class outside 0..10 of 11, unless dropped") {
  CHECK(span_problem(3, 9, 4, 0, 11).empty());
  CHECK(span_problem(3, 3, 10, 1, 11).empty());
  CHECK(span_problem(3, 9, -1, 2, 11).empty());  // dropped: its class is not used
  CHECK(span_problem(3, 9, 4, 3, 11).find("kind 3") != std::string::npos);
  CHECK(span_problem(9, 3, 4, 0, 11).find("before the first") != std::string::npos);
  CHECK(span_problem(3, 9, 11, 0, 11).find("class 11 is not one of the model's 11 classes") != std::string::npos);
  CHECK_FALSE(span_problem(3, 9, -1, 1, 11).empty());
}

}  // TEST_SUITE
