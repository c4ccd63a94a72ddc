// The method registry (adapt/registry.hpp): names are unique and resolve; an unknown one is a
// usage error that lists them; what needs the source says so; and an entry computes exactly
// what the method's own function does with the same settings (a name means one computation).

#include <doctest/doctest.h>

#include <random>
#include <set>
#include <string>
#include <vector>

#include "myoflow/adapt/heuristic_rule.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/adapt/registry.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::adapt;

namespace {

constexpr std::size_t k_in = 6, k_classes = 3;

model::TsdDnn net_for_registry() {
  model::TsdDnnConfig c;
  c.n_inputs = k_in;
  c.n_classes = k_classes;
  c.hidden = {12, 12};
  c.seed = 7;
  return model::TsdDnn(c);
}

// Held gestures in time order, 30 windows a run; `shift` offsets and scales the other domain.
Dataset runs_of(std::size_t runs, double shift, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.5f);
  Dataset d;
  d.example_size = k_in;
  for (std::size_t r = 0; r < runs; ++r) {
    const auto c = static_cast<std::int32_t>(r % k_classes);
    for (int w = 0; w < 30; ++w) {
      for (std::size_t j = 0; j < k_in; ++j) {
        const double mean = j % k_classes == static_cast<std::size_t>(c) ? 2.0 : 0.0;
        d.x.push_back(static_cast<float>((1 + shift) * (mean + static_cast<double>(noise(rng))) + shift));
      }
      d.y.push_back(c);
      d.recording.push_back(static_cast<std::int32_t>(r));
    }
  }
  return d;
}

std::vector<float> predictions(model::Network& net, const Examples& e) {
  std::vector<float> p(e.size() * k_classes);
  net.predict(e.x.data(), e.size(), p.data());
  return p;
}

struct Trained {
  model::TsdDnn net = net_for_registry();
  Dataset source = runs_of(9, 0.0, 1);
  Examples target = runs_of(9, 0.6, 2);
  Trained() {
    FitConfig f = fit_config(32);
    f.max_epochs = 8;
    train_supervised(net, source, f);
  }
};

}  // namespace

TEST_SUITE("adapt") {

TEST_CASE("the method registry: unique names, each described, an unknown name lists them all") {
  std::set<std::string> names;
  for (const Method& m : methods()) {
    CHECK(names.insert(std::string(m.name)).second);
    CHECK(!m.description.empty());
    CHECK((m.run != nullptr));
    CHECK(&find_method(m.name) == &m);
  }
  for (const char* n : {"adabn", "dann", "vada", "dirt-t", "mv", "scadann", "scadann-bn"}) CHECK(names.count(n) == 1);
  CHECK(!find_method("adabn").needs_source);
  CHECK(find_method("scadann-bn").needs_source);
  try {
    find_method("scadan");
    FAIL("an unknown method was accepted");
  } catch (const Error& e) {
    CHECK(e.code() == Exit::usage);
    CHECK(std::string(e.what()).find("scadann-bn") != std::string::npos);
  }
}

TEST_CASE("a registry method that needs the source refuses to run without it") {
  Trained t;
  MethodInputs in;
  in.target = &t.target;
  in.fit.max_epochs = 1;
  for (const Method& m : methods()) {
    if (!m.needs_source) continue;
    CAPTURE(m.name);
    CHECK_THROWS_AS(m.run(t.net, in), Error);
  }
  CHECK_NOTHROW(find_method("adabn").run(t.net, in));
}

TEST_CASE("registry entries compute what the methods' own functions compute with the same settings") {
  SUBCASE("dann with the caller's batch, epochs and seed") {
    Trained a, b;
    MethodInputs in;
    in.source = &a.source;
    in.target = &a.target;
    in.fit.batch = 32;
    in.fit.max_epochs = 3;
    in.fit.seed = 5;
    const MethodResult r = find_method("dann").run(a.net, in);
    DannConfig c;
    c.fit.batch = 32;
    c.fit.max_epochs = 3;
    c.fit.seed = 5;
    dann(b.net, b.source, b.target, c);
    CHECK(predictions(a.net, a.target) == predictions(b.net, b.target));
    CHECK(!r.optimizer.m.empty());
    CHECK(r.pseudo_labels.empty());
  }
  SUBCASE("scadann-bn: lengths from the calibration, statistics before step 2 and after step 3") {
    Trained a, b;
    MethodInputs in;
    in.source = &a.source;
    in.target = &a.target;
    in.fit.max_epochs = 2;
    const MethodResult r = find_method("scadann-bn").run(a.net, in);
    ScadannConfig c;
    c.heuristic = heuristic_from_calibration(b.source, b.net, in.hop_s, in.window_s);
    c.dann.fit.max_epochs = c.fit.max_epochs = 2;
    c.bn_before_labels = c.bn_after = true;
    const ScadannResult s = scadann(b.net, b.source, b.target, {}, c);
    CHECK(predictions(a.net, a.target) == predictions(b.net, b.target));
    CHECK(r.pseudo_labels == s.pseudo_labels);
    CHECK(r.pseudo_labelled.size() == s.pseudo_labelled.size());
  }
  SUBCASE("adabn at weight 1 is AdaBN; at a smaller weight it stops short of the target's statistics") {
    Trained a, b, c;
    MethodInputs in;
    in.target = &a.target;
    find_method("adabn").run(a.net, in);
    adabn(b.net, b.target);
    CHECK(predictions(a.net, a.target) == predictions(b.net, b.target));
    in.bn_weight = 0.5;
    find_method("adabn").run(c.net, in);
    CHECK(predictions(c.net, c.target) != predictions(b.net, b.target));
  }
}

}  // TEST_SUITE
