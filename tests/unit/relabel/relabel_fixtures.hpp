#pragma once
// The relabel/ fixtures (see their manifest.json) as the relabel tests read them: a set's
// softmax rows and sequence boundaries, its expected labels, and the heuristic's configuration
// from the manifest's parameters. Values are loaded, never written into the tests.

#include <doctest/doctest.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/relabel/stability.hpp"

namespace myoflow::test {

// A number under "parameters" in relabel/manifest.json, e.g. "theta_11_classes". There is no JSON
// library; the keys searched are unique in the parameters block.
inline double manifest_parameter(const std::string& key) {
  std::ifstream f(test::fixtures_dir() + "/relabel/manifest.json");
  REQUIRE_MESSAGE(f.good(), "cannot open relabel/manifest.json under ", test::fixtures_dir());
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  const auto params = text.find("\"parameters\"");
  REQUIRE(params != std::string::npos);
  const auto at = text.find("\"" + key + "\":", params);
  REQUIRE_MESSAGE(at != std::string::npos, "no parameter ", key, " in relabel/manifest.json");
  const char* start = text.c_str() + at + key.size() + 3;
  char* end = nullptr;
  const double v = std::strtod(start, &end);
  REQUIRE_MESSAGE(end != start, "parameter ", key, " is not a number");
  return v;
}

struct FixtureSet {
  std::string name;
  std::size_t n = 0, classes = 0;
  std::vector<float> probs;           // [segment][class], the stored float32 values
  std::vector<std::size_t> offsets;   // sequence boundaries
};

inline FixtureSet load_set(const std::string& name) {
  FixtureSet s;
  s.name = name;
  const auto p = test::fixture("relabel/" + name + "_probs.npy");
  REQUIRE(p.dtype == "<f4");
  REQUIRE(p.shape.size() == 2);
  s.n = p.shape[0];
  s.classes = p.shape[1];
  s.probs.assign(p.values.begin(), p.values.end());  // exact: the values were float32
  const auto o = test::fixture("relabel/" + name + "_offsets.npy");
  REQUIRE(o.shape.size() == 1);
  for (double v : o.values) s.offsets.push_back(static_cast<std::size_t>(v));
  return s;
}

inline std::vector<std::int32_t> load_labels(const std::string& file, std::size_t n) {
  const auto a = test::fixture("relabel/" + file);
  REQUIRE(a.shape.size() == 1);
  REQUIRE(a.shape[0] == n);
  std::vector<std::int32_t> v;
  v.reserve(n);
  for (double x : a.values) v.push_back(static_cast<std::int32_t>(x));
  return v;
}

// The manifest's configuration for a set: theta by class count (11: theta_11_classes, 7: theta_7_classes).
inline relabel::StabilityConfig fixture_config(std::size_t classes, bool look_back) {
  REQUIRE((classes == 11 || classes == 7));
  relabel::StabilityConfig cfg;
  cfg.window = static_cast<std::size_t>(manifest_parameter("W"));
  cfg.threshold = manifest_parameter(classes == 11 ? "theta_11_classes" : "theta_7_classes");
  cfg.max_unstable = static_cast<std::size_t>(manifest_parameter("L_same"));
  cfg.max_unstable_transition = static_cast<std::size_t>(manifest_parameter("L_trans"));
  cfg.look_back = look_back;
  cfg.look_back_segments = static_cast<std::size_t>(manifest_parameter("L_back"));
  cfg.entropy_jump = manifest_parameter("entropy_jump_nats");
  return cfg;
}

}  // namespace myoflow::test
