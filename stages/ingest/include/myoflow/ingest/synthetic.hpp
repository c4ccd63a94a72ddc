#pragma once
// A seeded generator of EMG-like signals for tests and benchmarks at any channel count and rate:
// band-limited Gaussian noise (a 2nd-order resonator around 100 Hz per channel) whose amplitude
// pattern over the channels depends on the gesture held. Gestures change every
// `gesture_s` seconds, cycling 0..n_gestures-1; the label of each block is the gesture of its
// first sample. Deterministic for a given seed. Not thread-safe; one instance per stream.

#include <cstdint>
#include <random>
#include <vector>

#include "myoflow/schemas.hpp"

namespace myoflow::ingest {

struct SyntheticConfig {
  std::uint32_t n_channels = 10;
  double sample_rate_hz = 1000.0;
  std::uint32_t n_gestures = 11;
  double gesture_s = 5.0;     // how long each gesture is held
  double amplitude = 100.0;   // peak channel RMS, in the units of the 3DC recordings
  std::uint64_t seed = 1;
};

class Synthetic {
 public:
  explicit Synthetic(const SyntheticConfig& cfg);  // throws Error on an impossible config
  /// Writes the next n_samples (<= msg::max_block_samples) into out.data; sets n_channels,
  /// n_samples, sample_rate_hz, first_sample_index. Returns the label of the first sample.
  std::int32_t fill(msg::SampleBlock& out, std::uint32_t n_samples) noexcept;

 private:
  SyntheticConfig cfg_;
  std::mt19937_64 rng_;
  std::normal_distribution<float> noise_{0.0f, 1.0f};
  std::vector<float> gain_;   // [gesture][channel]
  std::vector<float> state_;  // [channel][2] resonator history
  float a1_ = 0, a2_ = 0, b0_ = 0;
  std::uint64_t index_ = 0;
};

}  // namespace myoflow::ingest
