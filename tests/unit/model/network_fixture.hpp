#pragma once
// Shared by the network conformance tests: the fixtures' models/<net>/ folders (README, models
// section) loaded as float32 inputs and double expectations, and max-error helpers.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "myoflow/model/network.hpp"
#include "myoflow/runtime/npy.hpp"
#include "../support/fixtures.hpp"

namespace myoflow::test {

inline std::string model_dir(const std::string& net, const std::string& sub) {
  return fixtures_dir() + "/models/" + net + "/" + sub;
}

/// A fixture array rounded to float32 (the inputs are stored as <f4, so this is exact for them).
inline std::vector<float> fixture_f32(const std::string& relative) {
  const runtime::NpyArray a = fixture(relative);
  return {a.values.begin(), a.values.end()};
}

/// max |got - want| over a (rows, cols) view and a row-major expectation of the same size.
inline double max_abs_error(model::ConstTensorView got, const std::vector<double>& want) {
  double e = 0.0;
  const std::size_t n = got.dims.numel();
  if (n != want.size()) return std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) e = std::max(e, std::abs(static_cast<double>(got.data[i]) - want[i]));
  return e;
}

/// max |got - want| / max(|want|, floor).
inline double max_rel_error(const std::vector<double>& got, const std::vector<double>& want, double floor = 1e-12) {
  double e = 0.0;
  if (got.size() != want.size()) return std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < got.size(); ++i)
    e = std::max(e, std::abs(got[i] - want[i]) / std::max(std::abs(want[i]), floor));
  return e;
}

}  // namespace myoflow::test
