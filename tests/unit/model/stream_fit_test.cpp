#include "myoflow/model/stream_fit.hpp"

#include <limits>

#include <doctest/doctest.h>

using namespace myoflow::model;

TEST_SUITE("model.stream_fit") {

TEST_CASE("150 ms windows at 1000 Hz fit a model made for 1000 Hz and 150 ms, 2000 Hz or 300 samples do not") {
  ModelMeta m;
  m.sample_rate_hz = 1000.0;
  m.window_ms = 150.0;
  CHECK(stream_mismatch(m, 1000.0, 150).empty());
  const auto rate = stream_mismatch(m, 2000.0, 300);
  CHECK(rate.find("cut at 2000 Hz, the model was made for 1000 Hz") != std::string::npos);
  const auto window = stream_mismatch(m, 1000.0, 300);
  CHECK(window.find("windows are 300 samples") != std::string::npos);
  CHECK(window.find("150 ms windows (150 samples at 1000 Hz)") != std::string::npos);
}

TEST_CASE("what the metadata does not record (0) is not checked, but a frame rate that is no rate is refused") {
  ModelMeta m;  // a model made from an extract folder: no rate, no window
  CHECK(stream_mismatch(m, 2000.0, 17).empty());
  m.window_ms = 150.0;
  CHECK(stream_mismatch(m, 2000.0, 300).empty());  // 150 ms at the frames' own rate
  CHECK_FALSE(stream_mismatch(m, 0.0, 300).empty());
  CHECK_FALSE(stream_mismatch(m, std::numeric_limits<double>::quiet_NaN(), 300).empty());
}

}  // TEST_SUITE
