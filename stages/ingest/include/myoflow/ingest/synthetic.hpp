#pragma once
// A seeded generator of EMG-like signals for tests and benchmarks at any channel count and rate:
// band-limited Gaussian noise (a 2nd-order resonator around 100 Hz per channel) whose amplitude
// pattern over the channels depends on the gesture held. Deterministic for a given seed (with one
// standard library: std::normal_distribution's algorithm is the library's). Not thread-safe; one
// instance per stream.
//
// Schedule. Gesture slot k lasts transition_s + gesture_s: first a transition of transition_s in
// which each channel's amplitude moves from the previous gesture's to gesture k's along a raised
// cosine (slot 0 has none: it holds gesture k from its start), then gesture_s held. The label is
// the gesture of the slot from its first sample, i.e. the gesture asked for, as in the Long-term
// 3DC evaluation sessions. `protocol` order cycles 0..n_gestures-1; `shuffled` plays every cycle of
// n_gestures slots in a seeded random order (its own random stream: the noise is the same).
//
// Days. Day 0 is the reference. On day d the channel pattern is rotated by d * shift_channels
// around the armband (a fractional shift moves the smooth pattern between electrodes; an integer
// one is exactly a circular rotation of the channels) and channel c's gain is multiplied by
// exp(drift * w_c(d)), where w_c is a seeded random walk over days with N(0, 1) steps (w_c(0) = 0),
// the same walk for every day of one seed. The noise of day d > 0 has its own seed.
//
// With the defaults (no transition, day 0, protocol) the output is that of the first version.

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "myoflow/ingest/recording.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::ingest {

struct SyntheticConfig {
  std::uint32_t n_channels = 10;
  double sample_rate_hz = 1000.0;
  std::uint32_t n_gestures = 11;
  double gesture_s = 5.0;     // how long each gesture is held
  double amplitude = 100.0;   // peak channel RMS, in the units of the 3DC recordings
  std::uint64_t seed = 1;
  double transition_s = 0.0;  // gradual change before each gesture after the first, seconds
  bool shuffled = false;      // gestures of each cycle in a seeded random order
  std::uint32_t day = 0;      // 0 = reference placement and gains
  double shift_channels = 0.0;  // rotation of the channel pattern per day, in channels
  double drift = 0.0;           // std of the per-day step of each channel's log gain
};

class Synthetic {
 public:
  explicit Synthetic(const SyntheticConfig& cfg);  // throws Error(Exit::usage) on an impossible config
  /// Writes the next n_samples (<= msg::max_block_samples) into out.data; sets n_channels,
  /// n_samples, sample_rate_hz, first_sample_index. Returns the label of the first sample.
  std::int32_t fill(msg::SampleBlock& out, std::uint32_t n_samples) noexcept;
  /// Writes the next n_samples into out, [sample][channel] interleaved (n_samples * n_channels
  /// floats), and their labels into labels (n_samples); continues the same stream as fill().
  void generate(float* out, std::int32_t* labels, std::size_t n_samples) noexcept;
  /// A recording of the next n_samples: session_id = day, recording_id = 1000 * day.
  Recording record(std::size_t n_samples, std::string origin);

  const SyntheticConfig& config() const noexcept { return cfg_; }
  /// Channel amplitudes of gesture g on this day (the steady-state RMS), [channel].
  std::vector<float> pattern(std::uint32_t g) const;

 private:
  std::int32_t step(float* out) noexcept;  // one sample, out[channel]; returns its label
  std::uint32_t gesture_of_slot(std::uint64_t slot) noexcept;

  SyntheticConfig cfg_;
  std::mt19937_64 rng_;
  std::normal_distribution<float> noise_{0.0f, 1.0f};
  std::vector<float> gain_;   // [gesture][channel], this day's shift and drift applied
  std::vector<float> state_;  // [channel][2] resonator history
  // Shuffled order: the play order of cycle k sits in order_[k % 2] (a transition looks one slot
  // back, so at most two cycles are live), [2][gesture].
  std::vector<std::uint32_t> order_;
  std::uint64_t order_cycle_[2] = {~std::uint64_t{0}, ~std::uint64_t{0}};
  std::uint64_t hold_samples_ = 0, transition_samples_ = 0;
  float a1_ = 0, a2_ = 0, b0_ = 0;
  std::uint64_t index_ = 0;
};

/// The synthetic: source: days day, day+1, ..., one recording each of duration_s seconds.
struct SyntheticSourceConfig {
  SyntheticConfig generator;
  std::uint32_t days = 1;
  double duration_s = 0.0;  // 0: one pass through the gestures, n_gestures * (gesture_s + transition_s)
};
std::unique_ptr<Source> open_synthetic(const SyntheticSourceConfig& cfg);

}  // namespace myoflow::ingest
