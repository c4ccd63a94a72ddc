#include "myoflow/filter/streaming_filter.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/filter/butterworth.hpp"
#include "signal.hpp"

using namespace myoflow;
using namespace myoflow::filter;

namespace {

// The streaming fixtures: stream_raw.npy is (time, channel); ours are [channel][sample].
struct Stream {
  std::uint32_t n_channels = 0, n_samples = 0;
  std::vector<double> raw;  // [channel][sample]
};

Stream load_stream() {
  const auto a = test::fixture("filter/stream_raw.npy");
  REQUIRE(a.shape.size() == 2);
  Stream s{static_cast<std::uint32_t>(a.shape[1]), static_cast<std::uint32_t>(a.shape[0]),
           std::vector<double>(a.size(), 0.0)};
  for (std::uint32_t c = 0; c < s.n_channels; ++c)
    for (std::uint32_t n = 0; n < s.n_samples; ++n) s.raw[c * s.n_samples + n] = a.values[n * s.n_channels + c];
  return s;
}

// Pushes the stream through f in blocks of `block` samples, each copied into a block buffer whose
// rows are `block + 3` elements apart (strided, as a SampleBlock's are), filtered in place.
template <class T> std::vector<T> run_blocks(StreamingFilter& f, const Stream& s, std::uint32_t block) {
  const std::size_t stride = block + 3;
  std::vector<T> buf(s.n_channels * stride), out(s.raw.size());
  for (std::uint32_t start = 0; start < s.n_samples; start += block) {
    const std::uint32_t len = std::min(block, s.n_samples - start);
    for (std::uint32_t c = 0; c < s.n_channels; ++c)
      for (std::uint32_t n = 0; n < len; ++n) buf[c * stride + n] = static_cast<T>(s.raw[c * s.n_samples + start + n]);
    f.process(buf.data(), stride, buf.data(), stride, s.n_channels, len);
    for (std::uint32_t c = 0; c < s.n_channels; ++c)
      for (std::uint32_t n = 0; n < len; ++n) out[c * s.n_samples + start + n] = buf[c * stride + n];
  }
  return out;
}

// The manifest's measure: max over channels of max|got - want| / (1 + max|want| of the channel),
// want laid out (time, channel).
double worst_relative_error(const std::vector<double>& got, const runtime::NpyArray& want, const Stream& s) {
  double worst = 0.0;
  for (std::uint32_t c = 0; c < s.n_channels; ++c) {
    double peak = 0.0, err = 0.0;
    for (std::uint32_t n = 0; n < s.n_samples; ++n) {
      const double w = want.values[n * s.n_channels + c];
      peak = std::max(peak, std::fabs(w));
      err = std::max(err, std::fabs(got[c * s.n_samples + n] - w));
    }
    worst = std::max(worst, err / (1.0 + peak));
  }
  return worst;
}

constexpr double manifest_rtol = 1e-9;  // stream_sos_*.npy: |d| <= 1e-9 * (1 + max|y| of the channel)

}  // namespace

TEST_SUITE("filter.streaming_filter") {

TEST_CASE("stream_raw.npy fed 50 samples at a time equals stream_sos_continuous.npy and stream_sos_blocks50.npy to 1e-9 of the channel max") {
  const Stream s = load_stream();
  const auto continuous = test::fixture("filter/stream_sos_continuous.npy");
  const auto blocks50 = test::fixture("filter/stream_sos_blocks50.npy");
  REQUIRE(continuous.size() == s.raw.size());
  REQUIRE(blocks50.size() == s.raw.size());
  StreamingFilter f(butterworth_bandpass_sos({}, 1000.0), s.n_channels);
  const std::vector<double> y = run_blocks<double>(f, s, 50);
  CHECK(worst_relative_error(y, continuous, s) <= manifest_rtol);
  CHECK(worst_relative_error(y, blocks50, s) <= manifest_rtol);
}

TEST_CASE("blocks of 1, 7, 64 and all 5000 samples give the 50-sample output bit for bit, within 1e-9 of the fixture") {
  const Stream s = load_stream();
  const auto continuous = test::fixture("filter/stream_sos_continuous.npy");
  const Sos sos = butterworth_bandpass_sos({}, 1000.0);
  StreamingFilter f50(sos, s.n_channels);
  const std::vector<double> y50 = run_blocks<double>(f50, s, 50);
  for (std::uint32_t block : {1u, 7u, 64u, s.n_samples}) {
    INFO("block of " << block << " samples");
    StreamingFilter f(sos, s.n_channels);
    const std::vector<double> y = run_blocks<double>(f, s, block);
    CHECK(test::mismatches(y, y50) == 0);
    CHECK(worst_relative_error(y, continuous, s) <= manifest_rtol);
  }
}

TEST_CASE("after the 5000 samples, the state equals stream_sos_final_state.npy (scipy's zi) to 1e-9 of its largest value") {
  const Stream s = load_stream();
  const auto zi = test::fixture("filter/stream_sos_final_state.npy");  // [section][k][channel]
  StreamingFilter f(butterworth_bandpass_sos({}, 1000.0), s.n_channels);
  (void)run_blocks<double>(f, s, 50);
  REQUIRE(zi.shape.size() == 3);
  REQUIRE(zi.shape[0] == f.sos().sections.size());
  REQUIRE(zi.shape[2] == s.n_channels);
  double peak = 0.0, err = 0.0;
  for (std::size_t sec = 0; sec < zi.shape[0]; ++sec)
    for (std::size_t k = 0; k < 2; ++k)
      for (std::uint32_t c = 0; c < s.n_channels; ++c) {
        const double want = zi.at({sec, k, c});
        peak = std::max(peak, std::fabs(want));
        err = std::max(err, std::fabs(f.state(c, sec)[k] - want));
      }
  CHECK(err <= manifest_rtol * (1.0 + peak));
}

TEST_CASE("run with sos.npy itself, the recurrence is sosfilt's: output within 1e-13 of the channel max") {
  const Stream s = load_stream();
  const auto sos_npy = test::fixture("filter/sos.npy");
  const auto continuous = test::fixture("filter/stream_sos_continuous.npy");
  Sos sos;
  for (std::size_t i = 0; i < sos_npy.shape[0]; ++i) {
    std::array<double, 6> row{};
    for (std::size_t j = 0; j < 6; ++j) row[j] = sos_npy.at({i, j});
    sos.sections.push_back(row);
  }
  StreamingFilter f(sos, s.n_channels);
  CHECK(worst_relative_error(run_blocks<double>(f, s, 50), continuous, s) <= 1e-13);
}

TEST_CASE("float blocks give the double result rounded to float") {
  const Stream s = load_stream();
  const Sos sos = butterworth_bandpass_sos({}, 1000.0);
  StreamingFilter fd(sos, s.n_channels), ff(sos, s.n_channels);
  const std::vector<double> yd = run_blocks<double>(fd, s, 50);
  const std::vector<float> yf = run_blocks<float>(ff, s, 50);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < yd.size(); ++i) differing += yf[i] != static_cast<float>(yd[i]);
  CHECK(differing == 0);
}

TEST_CASE("in place (out == in) and out of place give the same 3 channels x 400 samples") {
  const Sos sos = butterworth_bandpass_sos({}, 1000.0);
  std::vector<double> x(3 * 400);
  for (std::size_t c = 0; c < 3; ++c) {
    const std::vector<double> tone = test::sine(40.0 + 70.0 * static_cast<double>(c), 1000.0, 400);
    std::copy(tone.begin(), tone.end(), x.begin() + static_cast<std::ptrdiff_t>(c * 400));
  }
  std::vector<double> out(x.size()), in_place = x;
  StreamingFilter(sos, 3).process(x.data(), 400, out.data(), 400, 3, 400);
  StreamingFilter(sos, 3).process(in_place.data(), 400, in_place.data(), 400, 3, 400);
  CHECK(test::mismatches(in_place, out) == 0);
}

TEST_CASE("reset() after 2500 samples makes the next 2500 equal a fresh filter's, bit for bit") {
  const Stream s = load_stream();
  const Sos sos = butterworth_bandpass_sos({}, 1000.0);
  const std::uint32_t half = s.n_samples / 2;
  const std::size_t stride = s.n_samples;
  std::vector<double> used(s.raw.size()), fresh(s.raw.size());
  StreamingFilter f(sos, s.n_channels);
  f.process(s.raw.data(), stride, used.data(), stride, s.n_channels, half);
  f.reset();
  const std::array<double, 2> rest{0.0, 0.0};
  for (std::uint32_t c = 0; c < s.n_channels; ++c)
    for (std::size_t sec = 0; sec < sos.sections.size(); ++sec) CHECK(f.state(c, sec) == rest);
  f.process(s.raw.data() + half, stride, used.data() + half, stride, s.n_channels, s.n_samples - half);
  StreamingFilter g(sos, s.n_channels);
  g.process(s.raw.data() + half, stride, fresh.data() + half, stride, s.n_channels, s.n_samples - half);
  std::size_t differing = 0;
  for (std::uint32_t c = 0; c < s.n_channels; ++c)
    for (std::uint32_t n = half; n < s.n_samples; ++n) differing += used[c * stride + n] != fresh[c * stride + n];
  CHECK(differing == 0);
}

TEST_CASE("no sections: the output is a copy of the input") {
  const std::vector<float> x{1.0f, -2.5f, 3.25f, 1e6f};
  std::vector<float> y(x.size());
  StreamingFilter(Sos{}, 1).process(x.data(), x.size(), y.data(), y.size(), 1, 4);
  CHECK(test::mismatches(y, x) == 0);
}

TEST_CASE("unusable sections or no channels throw Exit::usage naming the section and value") {
  SUBCASE("a0 not 1") {
    const std::string m = test::usage_error([] { StreamingFilter(Sos{{{1, 0, 0, 1, 0, 0}, {1, 0, 0, 2, 0, 0}}}, 1); });
    CHECK_MESSAGE(test::contains(m, "section 1 has a0 = 2; each section must be normalised to a0 = 1"), m);
  }
  SUBCASE("a coefficient that is not finite") {
    const double inf = std::numeric_limits<double>::infinity();
    const std::string m = test::usage_error([&] { StreamingFilter(Sos{{{1, 0, 0, 1, inf, 0}}}, 1); });
    CHECK_MESSAGE(test::contains(m, "section 0 coefficient 4 is inf"), m);
  }
  SUBCASE("0 channels") {
    const std::string m = test::usage_error([] { StreamingFilter(butterworth_bandpass_sos({}, 1000.0), 0); });
    CHECK_MESSAGE(test::contains(m, "needs at least 1 channel"), m);
  }
}

}  // TEST_SUITE
