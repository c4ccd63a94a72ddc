// The relabel stage's library (relabel/online_relabeller.hpp): sequences cut at each new session
// (or recording), spans that applied in order give the offline heuristic of each sequence, the
// refused rows, the first-decision delays and the dump.

#include "myoflow/relabel/online_relabeller.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <vector>

#include "myoflow/relabel/stability.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

using namespace myoflow;
using namespace myoflow::relabel;

namespace {

constexpr std::size_t k_classes = 3;

// Softmax rows of held gestures, `hold` windows each, with some confusion.
std::vector<float> rows(std::size_t n, std::size_t hold, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> p;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t c = (i / hold) % k_classes;
    float r[k_classes];
    float sum = 0;
    for (std::size_t k = 0; k < k_classes; ++k) sum += r[k] = (k == c ? 3.0f : 0.0f) + 2.5f * u(rng);
    for (float x : r) p.push_back(x / sum);
  }
  return p;
}

// Applies spans to a label per window index.
void apply_spans(const std::vector<Span>& spans, std::map<std::uint64_t, std::int32_t>& labels) {
  for (const Span& s : spans)
    for (std::uint64_t w = s.first_window; w <= s.last_window; ++w) labels[w] = s.gesture;
}

}  // namespace

TEST_SUITE("relabel.online") {

TEST_CASE("a new session finishes the sequence before it, and each sequence's spans give the offline labels") {
  OnlineRelabelConfig cfg;
  cfg.heuristic = stability_config_from_seconds(1.5, 2, 0.5, 0.05, 0.65, true);
  OnlineRelabeller r(cfg);
  const std::size_t n1 = 150, n2 = 120;
  const auto a = rows(n1, 40, 1), b = rows(n2, 30, 2);
  std::vector<Span> spans;
  std::map<std::uint64_t, std::int32_t> got;
  for (std::size_t i = 0; i < n1; ++i) r.push({a.data() + i * k_classes, k_classes}, 1000 + i, 1, 7, 0, spans);
  CHECK(r.sequences() == 0);
  for (std::size_t i = 0; i < n2; ++i) r.push({b.data() + i * k_classes, k_classes}, 5000 + i, 2, 8, 0, spans);
  CHECK(r.sequences() == 1);  // session 8's first row closed session 7's sequence
  r.finish(spans);
  CHECK(r.sequences() == 2);
  apply_spans(spans, got);
  const auto off1 = stability_labels(a.data(), n1, k_classes, cfg.heuristic);
  const auto off2 = stability_labels(b.data(), n2, k_classes, cfg.heuristic);
  for (std::size_t i = 0; i < n1; ++i) CHECK(got.at(1000 + i) == off1[i]);
  for (std::size_t i = 0; i < n2; ++i) CHECK(got.at(5000 + i) == off2[i]);
  // Spans name the model version of their newest window, and every window got a first decision.
  for (const Span& s : spans) CHECK(s.model_version == (s.first_window >= 5000 ? 2u : 1u));
  CHECK(r.delays().count() == n1 + n2);
  const auto seqs = r.take_finished();
  REQUIRE(seqs.size() == 2);
  CHECK(seqs[0].session == 7);
  CHECK(seqs[0].windows == n1);
  CHECK(seqs[1].windows == n2);
  CHECK(r.take_finished().empty());
}

TEST_CASE("a row of another class count or not a softmax is refused and the sequence goes on without it") {
  OnlineRelabelConfig cfg;
  cfg.method = OnlineRelabelConfig::Method::mv;
  cfg.mv_half_window = 5;
  OnlineRelabeller r(cfg);
  const auto a = rows(60, 20, 3);
  std::vector<Span> spans;
  for (std::size_t i = 0; i < 30; ++i) r.push({a.data() + i * k_classes, k_classes}, i, 1, 0, 0, spans);
  const std::vector<float> four = {0.25f, 0.25f, 0.25f, 0.25f}, nan = {0.5f, std::nanf(""), 0.5f};
  CHECK_THROWS_AS(r.push(four, 30, 1, 0, 0, spans), Error);
  CHECK_THROWS_AS(r.push(nan, 30, 1, 0, 0, spans), Error);
  for (std::size_t i = 30; i < 60; ++i) r.push({a.data() + i * k_classes, k_classes}, i, 1, 0, 0, spans);
  r.finish(spans);
  std::map<std::uint64_t, std::int32_t> got;
  apply_spans(spans, got);
  CHECK(got.size() == 60);  // every accepted window decided, none for the refused rows
  CHECK(r.sequences() == 1);
}

TEST_CASE("per recording, a new recording id starts a sequence, and the dump holds every finished one") {
  OnlineRelabelConfig cfg;
  cfg.by_recording = true;
  cfg.keep_dump = true;
  OnlineRelabeller r(cfg);
  const auto a = rows(80, 40, 4);
  std::vector<Span> spans;
  for (std::size_t i = 0; i < 80; ++i) r.push({a.data() + i * k_classes, k_classes}, i, 3, 0, i < 50 ? 1 : 2, spans);
  r.finish(spans);
  CHECK(r.sequences() == 2);
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-online-relabeller-dump").string();
  std::filesystem::remove_all(dir);
  r.write_dump(dir);
  const auto probs = runtime::read_npy(dir + "/probs.npy"), offsets = runtime::read_npy(dir + "/offsets.npy"),
             versions = runtime::read_npy(dir + "/versions.npy");
  CHECK(probs.shape == std::vector<std::size_t>{80, k_classes});
  CHECK(offsets.values == std::vector<double>{0, 50, 80});
  CHECK(versions.values == std::vector<double>(80, 3.0));
  std::filesystem::remove_all(dir);
}

}  // TEST_SUITE
