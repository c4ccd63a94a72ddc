// The adapt stage's guard: a candidate that loses source accuracy beyond the bound, disagrees with
// the kept pseudo-labels, collapses onto few classes or outputs non-finite values is rejected,
// with the reason; an unchanged or better one is accepted.

#include "myoflow/adapt/guard.hpp"

#include <doctest/doctest.h>

#include <random>

#include "myoflow/adapt/train.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::adapt;

namespace {

constexpr std::size_t k_in = 8, k_classes = 3;

Dataset blobs(std::size_t per_class, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.5f);
  Dataset d;
  d.example_size = k_in;
  for (std::size_t c = 0; c < k_classes; ++c)
    for (std::size_t w = 0; w < per_class; ++w) {
      for (std::size_t j = 0; j < k_in; ++j) d.x.push_back((j % k_classes == c ? 2.0f : 0.0f) + noise(rng));
      d.y.push_back(static_cast<std::int32_t>(c));
      d.recording.push_back(static_cast<std::int32_t>(c));
    }
  return d;
}

// The small TSD DNN these tests train on the blobs.
model::TsdDnnConfig small_config(std::uint64_t seed) {
  model::TsdDnnConfig c;
  c.n_inputs = k_in;
  c.n_classes = k_classes;
  c.seed = seed;
  return c;
}

void train_small(model::TsdDnn& net, const Dataset& source, int epochs) {
  FitConfig f = fit_config(32);
  f.max_epochs = epochs;
  f.lr = 0.01;
  train_supervised(net, source, f);
}

GuardMeasures good() {
  GuardMeasures m;
  m.current_source_accuracy = 0.90;
  m.candidate_source_accuracy = 0.88;
  m.source_windows = 100;
  m.agreement = 0.8;
  m.current_agreement = 0.95;
  m.pseudo_kept = 50;
  m.current_classes = m.candidate_classes = 6;
  return m;
}

}  // namespace

TEST_CASE("adapt guard accepts a candidate within the bound and rejects each failure with its reason") {
  const GuardConfig cfg;  // max_drop 0.05, min_agreement 0.5, min_class_ratio 0.5
  const auto ok = judge(cfg, good());
  CHECK(ok.accepted);
  CHECK(ok.reason.rfind("accepted", 0) == 0);

  auto m = good();
  m.candidate_source_accuracy = 0.84;  // 6 points down
  auto v = judge(cfg, m);
  CHECK_FALSE(v.accepted);
  CHECK(v.reason.find("source validation accuracy drops") != std::string::npos);

  m = good();
  m.candidate_source_accuracy = 0.8501;  // just within 5 points
  CHECK(judge(cfg, m).accepted);

  m = good();
  m.agreement = 0.3;
  v = judge(cfg, m);
  CHECK_FALSE(v.accepted);
  CHECK(v.reason.find("pseudo-labels") != std::string::npos);

  m = good();
  m.candidate_classes = 2;
  v = judge(cfg, m);
  CHECK_FALSE(v.accepted);
  CHECK(v.reason.find("collapsed") != std::string::npos);

  m = good();
  m.finite = false;
  CHECK_FALSE(judge(cfg, m).accepted);

  m = good();
  m.agreement = 0.0;
  m.pseudo_kept = 0;  // no pseudo-labels: nothing to agree with, not a failure
  CHECK(judge(cfg, m).accepted);

  GuardConfig bad;
  bad.max_drop = -0.1;
  CHECK_THROWS_AS(check(bad), Error);
  bad = GuardConfig{};
  bad.min_agreement = 1.5;
  CHECK_THROWS_AS(check(bad), Error);
}

TEST_CASE("adapt guard measures two networks: the same model passes, a zeroed one is rejected") {
  const Dataset source = blobs(60, 1), val = blobs(20, 2), target = blobs(30, 3);
  const model::TsdDnnConfig c = small_config(3);
  model::TsdDnn net(c);
  train_small(net, source, 30);
  model::ModelMeta meta;
  meta.class_names = {"0", "1", "2"};
  meta.feature_set = "test";
  const auto file = model::to_model_file(net, meta);
  auto current = model::network_from_model_file(file);
  auto same = model::network_from_model_file(file);
  // The pseudo-labels: the target's true classes on every other window (as a relabeller keeps some).
  std::vector<std::int32_t> pseudo(target.size(), -1);
  for (std::size_t i = 0; i < target.size(); i += 2) pseudo[i] = target.y[i];

  const auto m = measure_guard(*current, *same, val, target, pseudo);
  CHECK(m.source_windows == val.size());
  CHECK(m.current_source_accuracy > 0.9);
  CHECK(m.candidate_source_accuracy == m.current_source_accuracy);
  CHECK(m.agreement == m.current_agreement);
  CHECK(m.pseudo_kept == target.size() / 2);
  CHECK(m.current_classes == k_classes);
  CHECK(judge(GuardConfig{}, m).accepted);

  auto broken = model::network_from_model_file(file);
  for (const auto& name : broken->parameter_names())
    for (float& v : broken->tensor_data(name)) v = 0.0f;
  broken->parameters_changed();
  const auto b = measure_guard(*current, *broken, val, target, pseudo);
  CHECK(b.candidate_classes == 1);
  CHECK(b.candidate_source_accuracy < 0.5);
  const auto v = judge(GuardConfig{}, b);
  CHECK_FALSE(v.accepted);
  MESSAGE(v.reason);
  CHECK_THROWS_AS(measure_guard(*current, *same, val, target, std::vector<std::int32_t>(3, 0)), Error);
}

TEST_CASE("adapt guard bounds the drop against the starting model too, so swaps cannot drift down") {
  const GuardConfig cfg;  // max_drop 0.05
  // A chain of swaps, each 3 points below the model it replaces: against the served model alone
  // every one passes; against the starting model the second one (6 points down in all) fails.
  GuardMeasures m = good();
  m.start_source_accuracy = 0.90;
  m.current_source_accuracy = 0.90;
  m.candidate_source_accuracy = 0.87;
  CHECK(judge(cfg, m).accepted);
  m.current_source_accuracy = 0.87;
  m.candidate_source_accuracy = 0.84;
  auto v = judge(cfg, m);
  CHECK_FALSE(v.accepted);
  CHECK(v.reason.find("below the starting model's 90.00 %") != std::string::npos);
  CHECK(v.reason.find("drift across swaps") != std::string::npos);
  CHECK(v.reason.find("drops from") == std::string::npos);  // within the served bound
  MESSAGE(v.reason);
  m.start_source_accuracy = -1;  // not known: only the served bound, as before
  CHECK(judge(cfg, m).accepted);

  // A served model above the starting one: the served bound is the tighter and binds.
  m = good();
  m.start_source_accuracy = 0.85;
  m.current_source_accuracy = 0.95;
  m.candidate_source_accuracy = 0.89;
  v = judge(cfg, m);
  CHECK_FALSE(v.accepted);
  CHECK(v.reason.find("drops from 95.00 % to 89.00 %") != std::string::npos);
  CHECK(v.reason.find("starting model's") == std::string::npos);
  m.candidate_source_accuracy = 0.91;
  v = judge(cfg, m);
  CHECK(v.accepted);
  CHECK(v.reason.find("(starting model 85.00 %)") != std::string::npos);

  // Both bounds failed: both reasons are given.
  m.candidate_source_accuracy = 0.70;
  v = judge(cfg, m);
  CHECK_FALSE(v.accepted);
  CHECK(v.reason.find("drops from") != std::string::npos);
  CHECK(v.reason.find("drift across swaps") != std::string::npos);

  // Exactly at the start bound is allowed (the bound is inclusive, as the served one).
  m = good();
  m.start_source_accuracy = 0.90;
  m.current_source_accuracy = 0.86;
  m.candidate_source_accuracy = 0.8501;
  CHECK(judge(cfg, m).accepted);
}

TEST_CASE("adapt guard source_accuracy is the accuracy measure_guard reports for a network") {
  const Dataset source = blobs(60, 4), val = blobs(20, 5);
  const model::TsdDnnConfig c = small_config(5);
  model::TsdDnn net(c);
  train_small(net, source, 20);
  model::ModelMeta meta;
  meta.class_names = {"0", "1", "2"};
  meta.feature_set = "test";
  const auto file = model::to_model_file(net, meta);
  auto a = model::network_from_model_file(file);
  auto b = model::network_from_model_file(file);
  const auto m = measure_guard(*a, *b, val, val, std::vector<std::int32_t>(val.size(), -1));
  CHECK(m.start_source_accuracy < 0);  // left for the caller
  CHECK(source_accuracy(*a, val) == m.current_source_accuracy);
  CHECK(source_accuracy(*a, val) > 0.9);
  CHECK(source_accuracy(*a, Dataset{}) == 0.0);
}

TEST_CASE("adapt guard target evidence: a model that holds its predictions and the class prior passes, one that flickers or collapses does not") {
  const Dataset source = blobs(60, 1);
  const model::TsdDnnConfig c = small_config(3);
  model::TsdDnn net(c);
  train_small(net, source, 30);
  // A session in time order: each class held for 40 windows, twice.
  Dataset session;
  session.example_size = k_in;
  {
    const Dataset pool = blobs(80, 5);
    for (std::size_t rep = 0; rep < 2; ++rep)
      for (std::size_t cl = 0; cl < k_classes; ++cl)
        for (std::size_t w = 0; w < 40; ++w) {
          const std::size_t i = cl * 80 + rep * 40 + w;
          session.x.insert(session.x.end(), pool.example(i), pool.example(i) + k_in);
          session.y.push_back(static_cast<std::int32_t>(cl));
          session.recording.push_back(0);
        }
  }
  const auto prior = class_prior(source, k_classes);
  CHECK(prior[0] == doctest::Approx(1.0 / 3));
  const auto heuristic = relabel::stability_config_from_seconds(0.5, 1, 0.25, 0.05, 0.65, false);
  const TargetEvidence good = measure_target(net, session, heuristic, prior);
  CHECK(good.windows == session.size());
  CHECK(good.finite);
  CHECK(good.classes == k_classes);
  CHECK(good.stability > 0.9);
  CHECK(good.prior_distance < 0.1);

  // What a collapsed model predicts: one class throughout (here, a session of one gesture).
  Dataset one_class;
  one_class.example_size = k_in;
  one_class.x.assign(session.x.begin(), session.x.begin() + 40 * k_in);
  one_class.y.assign(40, 0);
  one_class.recording.assign(40, 0);
  const TargetEvidence bad = measure_target(net, one_class, heuristic, prior);
  CHECK(bad.classes == 1);
  CHECK(bad.prior_distance == doctest::Approx(2.0 / 3).epsilon(0.05));
  // Non-finite outputs are reported, never ranked.
  model::TsdDnn zeroed(c);
  for (const auto& name : zeroed.parameter_names())
    for (float& v : zeroed.tensor_data(name)) v = 0.0f;
  zeroed.parameters_changed();
  const TargetEvidence nan = measure_target(zeroed, session, heuristic, prior);
  if (!nan.finite) MESSAGE("a zeroed network's outputs are not finite, and measure_target says so");

  GuardMeasures m;
  m.current_source_accuracy = m.candidate_source_accuracy = 0.9;
  m.target = true;
  m.served_target = good;
  m.candidate_target = good;
  CHECK(judge(GuardConfig{}, m).accepted);
  m.candidate_target = bad;
  const auto v = judge(GuardConfig{}, m);
  CHECK_FALSE(v.accepted);
  CHECK(v.reason.find("class prior") != std::string::npos);
  // A flickering model: the heuristic keeps few of its windows.
  m.candidate_target = good;
  m.candidate_target.stability = good.stability - 0.2;
  const auto w = judge(GuardConfig{}, m);
  CHECK_FALSE(w.accepted);
  CHECK(w.reason.find("heuristic keeps") != std::string::npos);
  CHECK_THROWS_AS(measure_target(net, session, heuristic, std::vector<double>{1.0}), Error);
}

TEST_CASE("adapt guard prior floor: a short run of a stream of holds lies far from the prior, the whole stream not at all") {
  // Four classes held for 5 windows each, twice through: 40 windows, uniform prior.
  std::vector<std::int32_t> labels;
  for (int cycle = 0; cycle < 2; ++cycle)
    for (std::int32_t c = 0; c < 4; ++c) labels.insert(labels.end(), 5, c);
  const std::vector<double> prior(4, 0.25);
  // 5 windows: one class (0.75 from uniform) or two (0.5 or 0.55).
  CHECK(prior_distance_floor(labels, prior, 5) >= 0.5);
  CHECK(prior_distance_floor(labels, prior, 5) <= 0.75);
  // 20 windows, one cycle: every class in every run is one hold, whatever the start.
  CHECK(prior_distance_floor(labels, prior, 20) == doctest::Approx(0.0));
  CHECK(prior_distance_floor(labels, prior, 10) > prior_distance_floor(labels, prior, 15));
  CHECK(prior_distance_floor(labels, prior, 40) == 0.0);  // the whole session: nothing to compare
  CHECK(prior_distance_floor({}, prior, 10) == 0.0);

  // In the guard: both models within the floor count as equal; a candidate beyond it and
  // beyond the served model is refused.
  GuardMeasures m;
  m.current_source_accuracy = m.candidate_source_accuracy = 0.9;
  m.target = true;
  m.served_target.prior_distance = 0.10;
  m.candidate_target.prior_distance = 0.25;
  m.served_target.stability = m.candidate_target.stability = 1.0;
  CHECK_FALSE(judge(GuardConfig{}, m).accepted);  // no floor: farther than the served model
  m.prior_floor = 0.30;
  CHECK(judge(GuardConfig{}, m).accepted);        // both within what a right model would show
  m.candidate_target.prior_distance = 0.35;
  const auto v = judge(GuardConfig{}, m);
  CHECK_FALSE(v.accepted);                        // beyond the floor and the served model
  CHECK(v.reason.find("calibration windows lie 0.300") != std::string::npos);
}

TEST_CASE("adapt first response from the last session's model: only on better class-share evidence, and only if it passes the guard") {
  // current: the calibration model's first response; candidate: the last session's model, both
  // with the new session's batch-norm statistics.
  GuardMeasures m;
  m.current_source_accuracy = m.candidate_source_accuracy = m.start_source_accuracy = 0.95;
  m.target = true;
  m.served_target.windows = m.candidate_target.windows = 200;
  m.served_target.prior_distance = 0.20;
  m.candidate_target.prior_distance = 0.10;
  m.prior_floor = 0.05;
  FirstChoice c = choose_first_response(GuardConfig{}, m);
  CHECK(c.previous);  // closer to the prior, beyond the floor
  CHECK(c.reason.find("serves") != std::string::npos);
  CHECK(c.reason.find("0.100 from the prior against 0.200") != std::string::npos);

  // Equal evidence keeps the calibration model's: the default needs no evidence.
  m.candidate_target.prior_distance = 0.20;
  CHECK_FALSE(choose_first_response(GuardConfig{}, m).previous);
  // Both within the floor (the first seconds hold a few gestures): no evidence either way.
  m.prior_floor = 0.40;
  m.served_target.prior_distance = 0.35;
  m.candidate_target.prior_distance = 0.10;
  CHECK_FALSE(choose_first_response(GuardConfig{}, m).previous);
  // Better shares, but it has forgotten the calibration day: the guard refuses it.
  m.prior_floor = 0.05;
  m.candidate_source_accuracy = 0.80;
  c = choose_first_response(GuardConfig{}, m);
  CHECK_FALSE(c.previous);
  CHECK(c.reason.find("fails the guard") != std::string::npos);
  CHECK(c.verdict.find("source validation accuracy drops") != std::string::npos);
}
