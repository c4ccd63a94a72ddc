#include "myoflow/filter/sos.hpp"

#include <doctest/doctest.h>

#include <vector>

#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/notch.hpp"
#include "myoflow/filter/streaming_filter.hpp"
#include "signal.hpp"

using namespace myoflow;
using namespace myoflow::filter;

TEST_SUITE("filter.sos") {

TEST_CASE("concat of 4 and 1 sections lists the 4, then the 1, unchanged") {
  const Sos a = butterworth_bandpass_sos({}, 1000.0);
  const Sos b = notch_sos(50.0, 30.0, 1000.0);
  const Sos ab = concat(a, b);
  REQUIRE(ab.sections.size() == 5);
  for (std::size_t i = 0; i < 4; ++i) CHECK(ab.sections[i] == a.sections[i]);
  CHECK(ab.sections[4] == b.sections[0]);
  CHECK(concat(a, Sos{}).sections == a.sections);
  CHECK(concat(Sos{}, b).sections == b.sections);
}

TEST_CASE("filtering through concat(a, b) equals filtering through a, then b, bit for bit over 3000 samples") {
  const Sos a = butterworth_bandpass_sos({}, 1000.0);
  const Sos b = notch_sos(50.0, 30.0, 1000.0);
  std::vector<double> x = test::sine(50.0, 1000.0, 3000);
  const std::vector<double> tone = test::sine(130.0, 1000.0, 3000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] += tone[i];
  std::vector<double> both(x.size()), first(x.size()), second(x.size());
  StreamingFilter(concat(a, b), 1).process(x.data(), x.size(), both.data(), both.size(), 1, 3000);
  StreamingFilter(a, 1).process(x.data(), x.size(), first.data(), first.size(), 1, 3000);
  StreamingFilter(b, 1).process(first.data(), first.size(), second.data(), second.size(), 1, 3000);
  CHECK(test::mismatches(both, second) == 0);
}

}  // TEST_SUITE
