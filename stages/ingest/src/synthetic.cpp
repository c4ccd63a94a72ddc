#include "myoflow/ingest/synthetic.hpp"

#include <cmath>
#include <numbers>

#include "myoflow/runtime/error.hpp"

namespace myoflow::ingest {

Synthetic::Synthetic(const SyntheticConfig& cfg) : cfg_(cfg), rng_(cfg.seed) {
  if (cfg.n_channels < 1 || cfg.n_channels > msg::max_channels)
    throw Error(Exit::usage, "synthetic: channels={} is outside 1..{}", cfg.n_channels, msg::max_channels);
  if (!(cfg.sample_rate_hz >= 100.0 && cfg.sample_rate_hz <= 100'000.0))
    throw Error(Exit::usage, "synthetic: rate_hz={} is outside 100..100000", cfg.sample_rate_hz);
  if (cfg.n_gestures < 1 || cfg.n_gestures > 16 || !(cfg.gesture_s > 0.0))
    throw Error(Exit::usage, "synthetic: needs 1..16 gestures held for a positive time");
  // Gesture g activates the channels around position g/n of the armband (a smooth bump).
  gain_.resize(std::size_t{cfg.n_gestures} * cfg.n_channels);
  for (std::uint32_t g = 0; g < cfg.n_gestures; ++g)
    for (std::uint32_t c = 0; c < cfg.n_channels; ++c) {
      const double centre = cfg.n_channels * (static_cast<double>(g) / cfg.n_gestures);
      double d = std::abs(c - centre);
      d = std::min(d, cfg.n_channels - d);  // the armband is a ring
      const double rest = g == 0 ? 0.05 : 0.15;  // gesture 0 is "neutral": little activity
      gain_[g * cfg.n_channels + c] =
          static_cast<float>(cfg.amplitude * (g == 0 ? rest : rest + (1 - rest) * std::exp(-d * d / 2.0)));
    }
  // Resonator at 100 Hz (the bulk of surface EMG power), pole radius 0.9.
  const double w = 2 * std::numbers::pi * std::min(100.0, cfg.sample_rate_hz / 4) / cfg.sample_rate_hz;
  const double r = 0.9;
  a1_ = static_cast<float>(2 * r * std::cos(w));
  a2_ = static_cast<float>(-r * r);
  b0_ = static_cast<float>(std::sqrt((1 - r * r) * ((1 + r * r) * (1 + r * r) - 4 * r * r * std::cos(w) * std::cos(w)) /
                                     (1 + r * r)));  // unit output variance
  state_.assign(std::size_t{cfg.n_channels} * 2, 0.0f);
}

std::int32_t Synthetic::fill(msg::SampleBlock& out, std::uint32_t n_samples) noexcept {
  n_samples = std::min(n_samples, msg::max_block_samples);
  const auto samples_per_gesture = static_cast<std::uint64_t>(cfg_.gesture_s * cfg_.sample_rate_hz);
  out.n_channels = cfg_.n_channels;
  out.n_samples = n_samples;
  out.sample_rate_hz = cfg_.sample_rate_hz;
  out.first_sample_index = index_;
  const auto label = static_cast<std::int32_t>((index_ / samples_per_gesture) % cfg_.n_gestures);
  for (std::uint32_t s = 0; s < n_samples; ++s, ++index_) {
    const auto g = static_cast<std::uint32_t>((index_ / samples_per_gesture) % cfg_.n_gestures);
    for (std::uint32_t c = 0; c < cfg_.n_channels; ++c) {
      float* st = &state_[c * 2];
      const float y = b0_ * noise_(rng_) + a1_ * st[0] + a2_ * st[1];
      st[1] = st[0];
      st[0] = y;
      out.data[c][s] = gain_[g * cfg_.n_channels + c] * y;
    }
  }
  return label;
}

}  // namespace myoflow::ingest
