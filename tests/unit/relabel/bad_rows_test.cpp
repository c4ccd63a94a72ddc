// The online pseudo-labellers refuse a prediction row that is not a softmax (NaN, Inf, negative,
// not summing to 1): myoflow-relabel counts and logs the refusal and the sequence goes on, its
// state untouched by the bad row.

#include <limits>
#include <vector>

#include <doctest/doctest.h>

#include "myoflow/relabel/stability_stream.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::relabel;

TEST_SUITE("relabel.bad_rows") {

TEST_CASE("a NaN or an Inf in a prediction row is refused with an Error and later rows decide as if it never came") {
  StabilityConfig cfg;
  cfg.window = 5;
  const float stable[3] = {0.9f, 0.05f, 0.05f};
  const float nan_row[3] = {std::numeric_limits<float>::quiet_NaN(), 0.5f, 0.5f};
  const float inf_row[3] = {std::numeric_limits<float>::infinity(), 0.0f, 0.0f};
  StabilityStream with_bad(3, cfg), clean(3, cfg);
  std::vector<Decision> a, b;
  for (int i = 0; i < 8; ++i) {
    if (i == 3) {
      CHECK_THROWS_AS(with_bad.push(nan_row, a), Error);
      CHECK_THROWS_AS(with_bad.push(inf_row, a), Error);
    }
    with_bad.push(stable, a);
    clean.push(stable, b);
  }
  with_bad.finish(a);
  clean.finish(b);
  CHECK(a == b);
}

}  // TEST_SUITE
