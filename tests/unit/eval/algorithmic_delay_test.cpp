// The algorithmic delay of `myoflow bench latency` (eval/algorithmic_delay.hpp), read
// from graph files checked against the built stages.

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "myoflow/eval/algorithmic_delay.hpp"
#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/group_delay.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;

namespace {
std::vector<eval::DelayTerm> terms_of(const std::string& yaml, const std::string& sink) {
  const auto path = std::filesystem::temp_directory_path() / "myoflow-algorithmic-delay-test.yaml";
  std::ofstream(path) << yaml;
  const auto g = pipeline::load_graph(path.string());
  const auto checked = pipeline::check_graph(g, runtime::executable_dir());
  REQUIRE(checked.ok());
  auto t = eval::algorithmic_delay(g, checked, sink, 1000.0);
  std::filesystem::remove(path);
  return t;
}
// The term called `what`; a test fails (throws) if there is none.
const eval::DelayTerm& term(const std::vector<eval::DelayTerm>& t, const std::string& what) {
  for (const auto& x : t)
    if (x.what == what) return x;
  throw std::runtime_error("no delay term '" + what + "'");
}
}  // namespace

TEST_SUITE("tool.algorithmic_delay") {

TEST_CASE("classify graph: half the 150 ms window plus the band-pass group delay at 99.5 Hz") {
  const auto g = pipeline::load_graph(std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/classify.yaml");
  const auto checked = pipeline::check_graph(g, runtime::executable_dir());
  REQUIRE(checked.ok());
  const auto t = eval::algorithmic_delay(g, checked, "sink", 1000.0);
  REQUIRE(t.size() == 2);
  const auto& window = term(t, "half window");
  CHECK(window.ms == 75.0);
  CHECK(window.node == "features");
  const auto& filt = term(t, "filter group delay");
  const double expected =
      filter::group_delay_samples(filter::butterworth_bandpass_sos({}, 1000.0), std::sqrt(20.0 * 495.0), 1000.0);
  CHECK(filt.ms == doctest::Approx(expected));
  CHECK(filt.ms > 0.5);
  CHECK(filt.ms < 20);
  CHECK(eval::total_ms(t) == doctest::Approx(75.0 + expected));
  CHECK(filt.detail.find("geometric centre 99.5 Hz") != std::string::npos);
}

TEST_CASE("a multiple-vote relabel on the path to the sink adds 19 segments of 50 ms, a wider window its half") {
  const auto t = terms_of(R"(graph: votes
nodes:
  - { id: sink, stage: sink, params: { in: labels, type: LabelSpan } }
  - { id: relabel, stage: relabel, params: { in: predictions, out: labels, method: mv } }
  - { id: infer, stage: infer, params: { in: features, out: predictions, model_file: x.myom } }
  - { id: features, stage: features, params: { in: filtered, out: features, sets: tsd, window_ms: 200 } }
  - { id: filter, stage: filter, params: { in: raw, out: filtered, notch_hz: 50 } }
  - { id: ingest, stage: ingest, params: { source: "bundled:", out: raw } }
)",
                          "sink");
  CHECK(term(t, "vote delay").ms == doctest::Approx(950.0));
  CHECK(term(t, "half window").ms == 100.0);
  CHECK(term(t, "filter group delay").detail.find("50 Hz notch") != std::string::npos);
  for (const auto& x : t) CHECK(x.on_path);
}

TEST_CASE("a relabel that does not feed the sink is listed but not counted") {
  const auto t = terms_of(R"(graph: side
nodes:
  - { id: sink, stage: sink, params: { in: predictions, type: Prediction } }
  - { id: relabel, stage: relabel, params: { in: predictions, out: labels, method: heuristic } }
  - { id: infer, stage: infer, params: { in: features, out: predictions, model_file: x.myom } }
  - { id: features, stage: features, params: { in: raw, out: features, sets: tsd, filter: reference } }
  - { id: ingest, stage: ingest, params: { source: "bundled:", out: raw } }
)",
                          "sink");
  const auto& vote = term(t, "vote delay");
  CHECK_FALSE(vote.on_path);
  CHECK(vote.detail.find("stability heuristic") != std::string::npos);
  const auto& filt = term(t, "filter group delay");  // the reference mode filters in features
  CHECK(filt.node == "features");
  CHECK(eval::total_ms(t) == doctest::Approx(75.0 + filt.ms));
}

}  // TEST_SUITE
