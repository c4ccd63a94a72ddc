#pragma once
// A feature set: for windows of a fixed channel count and length, a fixed output shape and a
// compute() that fills it. Built-ins and plug-ins alike are FeatureSets made by a registry.
//
// Contract for implementers:
//   - validate and allocate in the factory (throw myoflow::Error with what is wrong);
//   - compute() neither allocates nor throws, writes exactly shape().size() values, and never
//     writes NaN or Inf: a value undefined on a window (e.g. the log of an all-zero channel)
//     becomes the stand-in the set documents, and compute() returns how many such values it wrote.

#include <array>
#include <cstdint>
#include <string>

#include "myoflow/schemas.hpp"

namespace myoflow::features {

/// Up to 3 dimensions, row-major; e.g. {4, 10, 24} for the spectrogram, {385} for TSD.
struct Shape {
  std::uint32_t n_dims = 1;
  std::array<std::uint32_t, 3> dims{0, 1, 1};
  std::uint32_t size() const noexcept {
    std::uint32_t n = 1;
    for (std::uint32_t i = 0; i < n_dims; ++i) n *= dims[i];
    return n;
  }
  friend bool operator==(const Shape&, const Shape&) = default;
};

/// One window: data[c * n_samples + s] is channel c, sample s (row-major [channel][sample]).
struct WindowView {
  const double* data = nullptr;
  std::uint32_t n_channels = 0;
  std::uint32_t n_samples = 0;
  double sample_rate_hz = 0;
  const double* channel(std::uint32_t c) const noexcept { return data + static_cast<std::size_t>(c) * n_samples; }
};

/// What a feature set is made for. Window length and rate are fixed for its lifetime.
struct FeatureConfig {
  std::uint32_t n_channels = 10;
  std::uint32_t n_samples = 150;
  double sample_rate_hz = 1000.0;
};

class FeatureSet {
 public:
  virtual ~FeatureSet() = default;
  virtual Shape shape() const noexcept = 0;
  /// Fills out[0 .. shape().size()); returns the number of undefined values replaced by stand-ins.
  virtual std::uint32_t compute(const WindowView& window, double* out) noexcept = 0;
};

/// The wire id of a feature-set name (schemas.hpp), as FeatureFrame::feature_set carries it.
using msg::feature_set_id;

}  // namespace myoflow::features
