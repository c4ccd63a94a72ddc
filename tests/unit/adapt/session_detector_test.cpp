#include "myoflow/adapt/session_detector.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "myoflow/features/pipeline.hpp"
#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/streaming_filter.hpp"
#include "myoflow/ingest/blocks.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow;
using namespace myoflow::adapt;

namespace {

/// TSD features of a source as `myoflow extract --features tsd` computes them (150 ms windows,
/// 50 ms hop, 10 ms blocks; `streaming`: the filter stage's default band-pass, reset at each
/// recording as the stage does; otherwise no filter). [window][feature], row-major.
struct Features {
  std::vector<float> values;
  std::size_t dims = 0;
  std::size_t windows() const { return dims == 0 ? 0 : values.size() / dims; }
};

Features tsd_features(const std::string& uri, bool streaming_filter) {
  auto source = ingest::open_source(uri);
  const auto& info = source->info();
  const auto block = static_cast<std::uint32_t>(std::lround(10 * info.sample_rate_hz / 1000.0));
  features::PipelineConfig cfg;
  cfg.sets = {"tsd"};
  features::FeaturePipeline pipeline(cfg, info.n_channels, info.sample_rate_hz);
  std::optional<filter::StreamingFilter> streaming;
  if (streaming_filter) streaming.emplace(filter::butterworth_bandpass_sos({}, info.sample_rate_hz), info.n_channels);
  Features f;
  std::vector<float> buf(std::size_t{msg::max_channels} * msg::max_block_samples);  // [channel][sample]
  while (auto rec = source->next()) {
    if (streaming) streaming->reset();
    ingest::for_each_block(*rec, block, [&](std::size_t first, std::uint32_t n, std::int32_t label) {
      ingest::copy_block(*rec, first, n, buf.data(), msg::max_block_samples);
      if (streaming) streaming->process(buf.data(), msg::max_block_samples, buf.data(), msg::max_block_samples, rec->n_channels, n);
      pipeline.push(buf.data(), msg::max_block_samples, n, rec->recording_id, rec->first_sample + first, label,
                    [&](const features::FeatureOutput& out) {
                      f.dims = out.shape.size();
                      for (std::uint32_t i = 0; i < out.shape.size(); ++i) f.values.push_back(static_cast<float>(out.values[i]));
                    });
    });
  }
  return f;
}

std::string kanoga_day(const std::string& root, int subject, int day) {
  return "kanoga:" + root + "?subject=" + std::to_string(subject) + "&day=" + std::to_string(day);
}

const std::string bundled_kanoga = std::string(MYOFLOW_SOURCE_DIR) + "/data/bundled/kanoga";

/// The windows at which the detector declares a change over the concatenated streams; the
/// largest score it saw, if asked.
std::vector<std::uint64_t> detections(SessionDetector& det, const std::vector<const Features*>& days, double* max_score = nullptr) {
  std::vector<std::uint64_t> at;
  double top = 0;
  for (const Features* f : days)
    for (std::size_t w = 0; w < f->windows(); ++w) {
      if (auto c = det.push(std::span<const float>(f->values).subspan(w * f->dims, f->dims))) at.push_back(c->window);
      if (std::isfinite(det.last_score())) top = std::max(top, det.last_score());
    }
  if (max_score != nullptr) *max_score = top;
  return at;
}

/// Gaussian windows, iid per feature, mean `shift`, standard deviation 1.
std::vector<float> noise(std::size_t windows, std::size_t dims, double shift, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(shift, 1.0);
  std::vector<float> v(windows * dims);
  for (auto& x : v) x = static_cast<float>(g(rng));
  return v;
}

}  // namespace

TEST_SUITE("adapt.session_detector") {

TEST_CASE("session detector: the bundled Kanoga days 1-2-3 (re-donned inward, outward) are each declared within 15 s of their start, and nothing else") {
  const SessionDetectorConfig cfg;
  const Features d1 = tsd_features(kanoga_day(bundled_kanoga, 1, 1), false);
  const Features d2 = tsd_features(kanoga_day(bundled_kanoga, 1, 2), false);
  const Features d3 = tsd_features(kanoga_day(bundled_kanoga, 1, 3), false);
  REQUIRE(d1.dims == 252);
  REQUIRE(d1.windows() == 896);
  REQUIRE(d2.windows() == 896);
  REQUIRE(d3.windows() == 896);
  SessionDetector det(cfg, calibrate(cfg, d1.values, d1.dims));
  MESSAGE("threshold " << det.threshold() << " (calibration's largest score " << det.threshold() / cfg.threshold_factor << ")");
  const auto at = detections(det, {&d1, &d2, &d3});
  REQUIRE(at.size() == 2);
  const std::uint64_t boundary[] = {896, 1792};
  for (std::size_t i = 0; i < 2; ++i) {
    const double delay_s = static_cast<double>(at[i] - boundary[i] + 1) * cfg.hop_s;
    MESSAGE("day " << i + 2 << " declared " << delay_s << " s after it began");
    CHECK(at[i] >= boundary[i]);
    CHECK(delay_s <= 15.0);
  }
  CHECK(det.refused() == 0);
}

TEST_CASE("session detector: no change is declared over the bundled 3DC test block (4 cycles of 11 gestures x 5 s)") {
  const SessionDetectorConfig cfg;
  const Features train = tsd_features("bundled:?split=train", true);
  const Features test = tsd_features("bundled:?split=test", true);
  REQUIRE(train.dims == 385);
  REQUIRE(test.windows() == 4096);
  SessionDetector det(cfg, calibrate(cfg, train.values, train.dims));
  double top = 0;
  CHECK(detections(det, {&test}, &top).empty());
  MESSAGE("largest score " << top << ": " << top / det.threshold() << " of the threshold " << det.threshold());
  CHECK(det.windows() == 4096);
}

TEST_CASE("session detector: no change is declared within any single bundled Kanoga day") {
  const SessionDetectorConfig cfg;
  const Features d1 = tsd_features(kanoga_day(bundled_kanoga, 1, 1), false);
  const auto cal = calibrate(cfg, d1.values, d1.dims);
  for (int day = 1; day <= 3; ++day) {
    CAPTURE(day);
    const Features f = day == 1 ? d1 : tsd_features(kanoga_day(bundled_kanoga, 1, day), false);
    SessionDetector det(cfg, cal);
    double top = 0;
    CHECK(detections(det, {&f}, &top).empty());
    MESSAGE("day " << day << ": largest score " << top / det.threshold() << " of the threshold");
  }
}

TEST_CASE("session detector: a step of 1 sd in the mean of 16 noise features is declared within test_s, a constant stream never") {
  SessionDetectorConfig cfg;
  const std::size_t dims = 16;
  const auto cal = calibrate(cfg, noise(2000, dims, 0.0, 1), dims);
  CHECK(cal.null_max > 0);
  CHECK(cal.null_max < 0.3);  // ~sqrt(1/L + 1/R) = 0.087 for independent windows; a margin for the max
  SUBCASE("a step") {
    SessionDetector det(cfg, cal);
    const auto before = noise(1000, dims, 0.0, 2), after = noise(1000, dims, 1.0, 3);
    std::vector<std::uint64_t> at;
    for (const auto* v : {&before, &after})
      for (std::size_t w = 0; w < 1000; ++w)
        if (auto c = det.push(std::span<const float>(*v).subspan(w * dims, dims))) {
          at.push_back(c->window);
          CHECK(c->score > c->threshold);
        }
    REQUIRE(at.size() == 1);
    CHECK(at[0] >= 1000);
    CHECK(at[0] < 1000 + det.test_windows());
  }
  SUBCASE("a step of 0.02 sd is not") {
    SessionDetector det(cfg, cal);
    const auto before = noise(1000, dims, 0.0, 2), after = noise(1000, dims, 0.02, 3);
    std::size_t n = 0;
    for (const auto* v : {&before, &after})
      for (std::size_t w = 0; w < 1000; ++w) n += det.push(std::span<const float>(*v).subspan(w * dims, dims)).has_value();
    CHECK(n == 0);
  }
  SUBCASE("a constant stream") {
    SessionDetector det(cfg, cal);
    const std::vector<float> x(dims, 0.5f);
    std::size_t n = 0;
    for (int w = 0; w < 3000; ++w) n += det.push(x).has_value();
    CHECK(n == 0);
    CHECK(det.last_score() == doctest::Approx(0.0));
  }
}

TEST_CASE("session detector: the streamed score equals the documented formula computed from scratch, to 1e-9, after 1500 windows") {
  // The ring's running sums are recomputed every L + R pushes; 1500 windows cross that twice.
  SessionDetectorConfig cfg;
  const std::size_t dims = 6;
  const auto cal = calibrate(cfg, noise(800, dims, 0.0, 4), dims);
  SessionDetector det(cfg, cal);
  const std::size_t n = 1500, l = det.test_windows(), r = det.reference_windows();
  auto v = noise(n, dims, 0.0, 5);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] += static_cast<float>(0.3 * std::sin(0.01 * static_cast<double>(i)));  // slow drift
  std::size_t declared = 0;
  for (std::size_t w = 0; w < n; ++w) declared += det.push(std::span<const float>(v).subspan(w * dims, dims)).has_value();
  REQUIRE(declared == 0);
  // z = W (x - mu) for the last L + R windows; [window][dim]
  std::vector<double> z((l + r) * dims);
  for (std::size_t k = 0; k < l + r; ++k)
    for (std::size_t o = 0; o < dims; ++o) {
      double acc = 0;
      for (std::size_t i = 0; i < dims; ++i)
        acc += cal.whitening[o * dims + i] * (static_cast<double>(v[(n - l - r + k) * dims + i]) - cal.mean[i]);
      z[k * dims + o] = acc;
    }
  std::vector<double> mr(dims, 0.0), mt(dims, 0.0);
  for (std::size_t k = 0; k < l + r; ++k)
    for (std::size_t o = 0; o < dims; ++o) (k < r ? mr : mt)[o] += z[k * dims + o] / static_cast<double>(k < r ? r : l);
  double shift = 0, spread = 0;
  for (std::size_t o = 0; o < dims; ++o) shift += (mt[o] - mr[o]) * (mt[o] - mr[o]);
  for (std::size_t k = 0; k < r; ++k)
    for (std::size_t o = 0; o < dims; ++o) spread += (z[k * dims + o] - mr[o]) * (z[k * dims + o] - mr[o]) / static_cast<double>(r);
  CHECK(det.last_score() == doctest::Approx(std::sqrt(shift / spread)).epsilon(1e-9));
}

TEST_CASE("session detector: a NaN, an Inf or a wrong length is refused and counted, and changes nothing") {
  SessionDetectorConfig cfg;
  const std::size_t dims = 8;
  const auto cal = calibrate(cfg, noise(1000, dims, 0.0, 1), dims);
  SessionDetector a(cfg, cal), b(cfg, cal);
  const auto v = noise(900, dims, 0.0, 7);
  std::vector<float> bad(dims, 1.0f);
  for (std::size_t w = 0; w < 900; ++w) {
    const auto x = std::span<const float>(v).subspan(w * dims, dims);
    (void)a.push(x);
    if (w % 100 == 0) {
      bad[w % dims] = w % 200 == 0 ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
      CHECK_FALSE(b.push(bad).has_value());
      CHECK_FALSE(b.push(std::span<const float>(bad).first(dims - 1)).has_value());
      bad.assign(dims, 1.0f);
    }
    (void)b.push(x);
  }
  CHECK(b.refused() == 18);
  CHECK(b.windows() == 900 + 18);
  CHECK(a.last_score() == b.last_score());  // the same windows, the same state
  CHECK(std::isfinite(b.last_score()));
}

TEST_CASE("session detector: a bad configuration or calibration is refused with the numbers") {
  SessionDetectorConfig cfg;
  cfg.test_s = 0.07;
  CHECK_THROWS_AS(check(cfg), Error);
  cfg = {};
  cfg.shrinkage = 0;
  CHECK_THROWS_AS(check(cfg), Error);
  cfg = {};
  try {
    (void)calibrate(cfg, noise(100, 4, 0.0, 1), 4);
    FAIL("a calibration shorter than L + R was accepted");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("100 windows") != std::string::npos);
    CHECK(e.code() == Exit::data);
  }
  auto v = noise(700, 4, 0.0, 1);
  v[5] = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(calibrate(cfg, v, 4), Error);
}

// The long-term evaluation (docs/selfcal.md, "Sessions without an id"): skipped unless
// MYOFLOW_LONGTERM names the Kanoga 2020 root (e.g. ../shared/data/longterm-myo-kanoga2020).
// Each subject: calibrated on day 1, days 1..30 streamed back to back (29 re-donnings). A
// declaration counts for a day if it is the first within test_s + reference_s of its start;
// any other is a false alarm. MYOFLOW_SESSION_FACTOR overrides threshold_factor (a sweep).
TEST_CASE("session detector: long-term Kanoga evaluation, days 1-30 of subjects 1-3 concatenated (MYOFLOW_LONGTERM)") {
  const char* root = std::getenv("MYOFLOW_LONGTERM");
  if (root == nullptr || *root == '\0') return;
  SessionDetectorConfig cfg;
  if (const char* f = std::getenv("MYOFLOW_SESSION_FACTOR")) cfg.threshold_factor = std::atof(f);
  const int days = 30;
  // day_placement.csv: "day,placement" (N, I, O), a header line first.
  std::vector<char> placement(days + 1, '?');
  {
    std::FILE* pf = std::fopen((std::string(root) + "/day_placement.csv").c_str(), "r");
    REQUIRE(pf != nullptr);
    char line[64];
    while (std::fgets(line, sizeof line, pf) != nullptr) {
      int day = 0;
      char p = 0;
      if (std::sscanf(line, "%d,%c", &day, &p) == 2 && day >= 1 && day <= days) placement[static_cast<std::size_t>(day)] = p;
    }
    std::fclose(pf);
  }
  std::size_t boundaries = 0, hits = 0, false_alarms = 0, windows = 0, moved = 0, moved_hits = 0;
  std::vector<double> delays;
  for (int subject = 1; subject <= 3; ++subject) {
    std::vector<Features> f;
    for (int day = 1; day <= days; ++day) f.push_back(tsd_features(kanoga_day(root, subject, day), false));
    SessionDetector det(cfg, calibrate(cfg, f[0].values, f[0].dims));
    std::vector<std::uint64_t> starts;  // first window of each day
    std::uint64_t n = 0;
    std::vector<const Features*> all;
    for (const auto& d : f) {
      starts.push_back(n);
      n += d.windows();
      all.push_back(&d);
    }
    const auto at = detections(det, all);
    windows += n;
    std::size_t s_hits = 0, s_fa = 0;
    std::vector<bool> found(starts.size(), false);
    for (const auto w : at) {
      // Which day is it in, and is it within the stated delay (L + R) of that day's start?
      const auto day = static_cast<std::size_t>(std::upper_bound(starts.begin(), starts.end(), w) - starts.begin()) - 1;
      const double delay_s = static_cast<double>(w - starts[day] + 1) * cfg.hop_s;
      if (day > 0 && !found[day] && delay_s <= cfg.test_s + cfg.reference_s) {
        found[day] = true;
        ++s_hits;
        delays.push_back(delay_s);
      } else {
        ++s_fa;
      }
    }
    std::string marks;
    for (std::size_t d = 1; d < starts.size(); ++d) {
      const bool changed = placement[d] != placement[d + 1];
      moved += changed;
      moved_hits += changed && found[d];
      marks += found[d] ? (changed ? 'X' : 'x') : (changed ? 'O' : 'o');
    }
    MESSAGE("subject " << subject << ": " << s_hits << " of " << starts.size() - 1 << " day starts declared, " << s_fa
                       << " false alarms over " << static_cast<double>(n) * cfg.hop_s / 60 << " min; threshold " << det.threshold()
                       << "; days 2.." << days << " (X/x declared, O/o missed; capital: the placement changed): " << marks);
    boundaries += starts.size() - 1;
    hits += s_hits;
    false_alarms += s_fa;
  }
  std::sort(delays.begin(), delays.end());
  const double hours = static_cast<double>(windows) * cfg.hop_s / 3600;
  MESSAGE("all (threshold_factor " << cfg.threshold_factor << "): " << hits << " of " << boundaries << " day starts declared ("
                  << 100.0 * static_cast<double>(hits) / static_cast<double>(boundaries) << " %; " << moved_hits << " of " << moved
                  << " where the placement changed, " << hits - moved_hits << " of " << boundaries - moved << " where it did not), "
                  << false_alarms << " false alarms in " << hours * 60 << " min (" << static_cast<double>(false_alarms) / hours
                  << " per hour); delay median " << (delays.empty() ? 0 : delays[delays.size() / 2]) << " s, max "
                  << (delays.empty() ? 0 : delays.back()) << " s");
}

}  // TEST_SUITE
