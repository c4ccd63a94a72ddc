#include "myoflow/ingest/synthetic.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include <fmt/format.h>

#include "list_source.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::ingest {

namespace {

// Seeds of the generator's independent streams, derived from the one user seed.
constexpr std::uint64_t day_seed_mix = 0x9E3779B97F4A7C15ull;
constexpr std::uint64_t drift_seed_mix = 0xD1B54A32D192ED03ull;
constexpr std::uint64_t order_seed_mix = 0x8CB92BA72F3D8DD7ull;

// SplitMix64's finaliser: decorrelates seeds that differ in a few bits.
constexpr std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

Synthetic::Synthetic(const SyntheticConfig& cfg)
    : cfg_(cfg), rng_(cfg.seed ^ (day_seed_mix * cfg.day)) {
  if (cfg.n_channels < 1 || cfg.n_channels > msg::max_channels)
    throw Error(Exit::usage, "synthetic: channels={} is outside 1..{}", cfg.n_channels, msg::max_channels);
  if (!(cfg.sample_rate_hz >= 100.0 && cfg.sample_rate_hz <= 100'000.0))
    throw Error(Exit::usage, "synthetic: rate_hz={} is outside 100..100000", cfg.sample_rate_hz);
  if (cfg.n_gestures < 1 || cfg.n_gestures > 16 || !(cfg.gesture_s > 0.0) || !std::isfinite(cfg.gesture_s))
    throw Error(Exit::usage, "synthetic: needs 1..16 gestures held for a positive time");
  if (!(cfg.transition_s >= 0.0) || !std::isfinite(cfg.transition_s))
    throw Error(Exit::usage, "synthetic: transition_s={} must be 0 or more seconds", cfg.transition_s);
  if (!std::isfinite(cfg.shift_channels) || !(cfg.drift >= 0.0) || !std::isfinite(cfg.drift))
    throw Error(Exit::usage, "synthetic: shift={} must be finite and drift={} 0 or more", cfg.shift_channels, cfg.drift);
  if (cfg.day > 4'000'000)
    throw Error(Exit::usage, "synthetic: day={} is beyond 4000000 (recording_id is 1000 * day)", cfg.day);
  if (!(cfg.amplitude >= 0.0) || !std::isfinite(cfg.amplitude))
    throw Error(Exit::usage, "synthetic: amplitude={} must be 0 or more", cfg.amplitude);
  if (cfg.gesture_s > 1e9 || cfg.transition_s > 1e9)
    throw Error(Exit::usage, "synthetic: gesture_s={} and transition_s={} must be at most 1e9 s", cfg.gesture_s,
                cfg.transition_s);
  hold_samples_ = static_cast<std::uint64_t>(cfg.gesture_s * cfg.sample_rate_hz);
  transition_samples_ = static_cast<std::uint64_t>(cfg.transition_s * cfg.sample_rate_hz);
  if (hold_samples_ < 1)
    throw Error(Exit::usage, "synthetic: gesture_s={} is shorter than one sample at {} Hz", cfg.gesture_s,
                cfg.sample_rate_hz);

  // Day d's gain of channel c: exp(drift * w_c(d)), w_c a random walk with N(0, 1) steps.
  std::vector<double> day_gain(cfg.n_channels, 1.0);
  if (cfg.drift > 0.0 && cfg.day > 0) {
    std::mt19937_64 walk_rng(cfg.seed ^ drift_seed_mix);
    std::normal_distribution<double> step(0.0, 1.0);
    std::vector<double> w(cfg.n_channels, 0.0);
    for (std::uint32_t d = 1; d <= cfg.day; ++d)
      for (auto& x : w) x += step(walk_rng);
    for (std::uint32_t c = 0; c < cfg.n_channels; ++c) day_gain[c] = std::exp(cfg.drift * w[c]);
  }
  // Gesture g activates the channels around position g/n of the armband (a smooth bump), rotated
  // by day * shift channels.
  const double n = cfg.n_channels;
  const double rotation = std::fmod(static_cast<double>(cfg.day) * cfg.shift_channels, n);
  gain_.resize(std::size_t{cfg.n_gestures} * cfg.n_channels);
  for (std::uint32_t g = 0; g < cfg.n_gestures; ++g)
    for (std::uint32_t c = 0; c < cfg.n_channels; ++c) {
      double centre = n * (static_cast<double>(g) / cfg.n_gestures) + rotation;
      if (centre >= n) centre -= n;
      if (centre < 0) centre += n;
      double d = std::abs(c - centre);
      d = std::min(d, n - d);  // the armband is a ring
      const double rest = g == 0 ? 0.05 : 0.15;  // gesture 0 is "neutral": little activity
      gain_[g * cfg.n_channels + c] = static_cast<float>(
          cfg.amplitude * (g == 0 ? rest : rest + (1 - rest) * std::exp(-d * d / 2.0)) * day_gain[c]);
    }
  // Resonator at 100 Hz (the bulk of surface EMG power), pole radius 0.9.
  const double w = 2 * std::numbers::pi * std::min(100.0, cfg.sample_rate_hz / 4) / cfg.sample_rate_hz;
  const double r = 0.9;
  a1_ = static_cast<float>(2 * r * std::cos(w));
  a2_ = static_cast<float>(-r * r);
  b0_ = static_cast<float>(std::sqrt((1 - r * r) * ((1 + r * r) * (1 + r * r) - 4 * r * r * std::cos(w) * std::cos(w)) /
                                     (1 + r * r)));  // unit output variance
  state_.assign(std::size_t{cfg.n_channels} * 2, 0.0f);
  order_.resize(std::size_t{2} * cfg.n_gestures);
}

std::vector<float> Synthetic::pattern(std::uint32_t g) const {
  const auto* p = &gain_[std::size_t{g % cfg_.n_gestures} * cfg_.n_channels];
  return {p, p + cfg_.n_channels};
}

std::uint32_t Synthetic::gesture_of_slot(std::uint64_t slot) noexcept {
  const std::uint64_t cycle = slot / cfg_.n_gestures;
  const auto pos = static_cast<std::size_t>(slot % cfg_.n_gestures);
  if (!cfg_.shuffled) return static_cast<std::uint32_t>(pos);
  const std::size_t k = cycle % 2;
  std::uint32_t* order = &order_[k * cfg_.n_gestures];
  if (order_cycle_[k] != cycle) {
    // Each cycle's order from a generator of its own, seeded from (seed, day, cycle), whatever
    // was played before; mt19937_64 is specified exactly, so the order is the same everywhere.
    // No allocation: this runs inside fill().
    std::mt19937_64 rng(splitmix64(cfg_.seed ^ order_seed_mix ^ splitmix64((std::uint64_t{cfg_.day} << 40) ^ cycle)));
    std::iota(order, order + cfg_.n_gestures, 0u);
    detail::seeded_shuffle(order, cfg_.n_gestures, rng);
    order_cycle_[k] = cycle;
  }
  return order[pos];
}

std::int32_t Synthetic::step(float* out) noexcept {
  const std::uint64_t slot_samples = hold_samples_ + transition_samples_;
  const std::uint64_t slot = index_ / slot_samples;
  const std::uint64_t at = index_ % slot_samples;
  const std::uint32_t g = gesture_of_slot(slot);
  const float* gain = &gain_[std::size_t{g} * cfg_.n_channels];
  // In a transition, each channel's amplitude moves from the previous gesture's along a raised cosine.
  const float* from = nullptr;
  float w = 1.0f;
  if (at < transition_samples_ && slot > 0) {
    from = &gain_[std::size_t{gesture_of_slot(slot - 1)} * cfg_.n_channels];
    w = static_cast<float>(0.5 - 0.5 * std::cos(std::numbers::pi * static_cast<double>(at) /
                                                static_cast<double>(transition_samples_)));
  }
  for (std::uint32_t c = 0; c < cfg_.n_channels; ++c) {
    float* st = &state_[c * 2];
    const float y = b0_ * noise_(rng_) + a1_ * st[0] + a2_ * st[1];
    st[1] = st[0];
    st[0] = y;
    const float a = from == nullptr ? gain[c] : (1.0f - w) * from[c] + w * gain[c];
    out[c] = a * y;
  }
  ++index_;
  return static_cast<std::int32_t>(g);
}

std::int32_t Synthetic::fill(msg::SampleBlock& out, std::uint32_t n_samples) noexcept {
  n_samples = std::min(n_samples, msg::max_block_samples);
  out.n_channels = cfg_.n_channels;
  out.n_samples = n_samples;
  out.sample_rate_hz = cfg_.sample_rate_hz;
  out.first_sample_index = index_;
  std::int32_t label = -1;
  float sample[msg::max_channels];
  for (std::uint32_t s = 0; s < n_samples; ++s) {
    const std::int32_t l = step(sample);
    if (s == 0) label = l;
    for (std::uint32_t c = 0; c < cfg_.n_channels; ++c) out.data[c][s] = sample[c];
  }
  if (n_samples == 0) label = static_cast<std::int32_t>(gesture_of_slot(index_ / (hold_samples_ + transition_samples_)));
  return label;
}

void Synthetic::generate(float* out, std::int32_t* labels, std::size_t n_samples) noexcept {
  for (std::size_t s = 0; s < n_samples; ++s) labels[s] = step(out + s * cfg_.n_channels);
}

Recording Synthetic::record(std::size_t n_samples, std::string origin) {
  Recording r;
  r.origin = std::move(origin);
  r.session_id = cfg_.day;
  r.recording_id = 1000 * cfg_.day;
  r.n_channels = cfg_.n_channels;
  r.sample_rate_hz = cfg_.sample_rate_hz;
  r.samples.resize(n_samples * cfg_.n_channels);
  r.labels.resize(n_samples);
  generate(r.samples.data(), r.labels.data(), n_samples);
  return r;
}

std::unique_ptr<Source> open_synthetic(const SyntheticSourceConfig& cfg) {
  const Synthetic probe(cfg.generator);  // validates the generator's config now
  const SyntheticConfig& g = cfg.generator;
  if (cfg.days < 1) throw Error(Exit::usage, "synthetic: days={} must be 1 or more", cfg.days);
  if (g.day + std::uint64_t{cfg.days} > 4'000'001)
    throw Error(Exit::usage, "synthetic: day={} days={} runs past the last day number", g.day, cfg.days);
  if (!(cfg.duration_s >= 0.0) || !std::isfinite(cfg.duration_s))
    throw Error(Exit::usage, "synthetic: duration_s={} must be 0 (one pass through the gestures) or more", cfg.duration_s);
  const double slot_s = (static_cast<double>(g.n_gestures) *
                         static_cast<double>(static_cast<std::uint64_t>(g.gesture_s * g.sample_rate_hz) +
                                             static_cast<std::uint64_t>(g.transition_s * g.sample_rate_hz))) /
                        g.sample_rate_hz;
  const double duration_s = cfg.duration_s > 0.0 ? cfg.duration_s : slot_s;
  const double n = std::round(duration_s * g.sample_rate_hz);
  if (n < 1.0 || n * g.n_channels > static_cast<double>(std::uint64_t{1} << 30))
    throw Error(Exit::usage, "synthetic: duration_s={} gives {} samples per day: need 1 .. 2^30 values", duration_s, n);
  const auto n_samples = static_cast<std::size_t>(n);
  std::vector<detail::ListSource::Loader> loaders;
  for (std::uint32_t i = 0; i < cfg.days; ++i) {
    SyntheticConfig day_cfg = g;
    day_cfg.day = g.day + i;
    loaders.emplace_back([day_cfg, n_samples] {
      const auto& c = day_cfg;
      Synthetic gen(c);
      return gen.record(n_samples,
                        fmt::format("synthetic:?channels={}&rate_hz={}&gestures={}&gesture_s={}&transition_s={}&"
                                    "amplitude={}&shift={}&drift={}&order={}&seed={}&day={}&duration_s={}",
                                    c.n_channels, c.sample_rate_hz, c.n_gestures, c.gesture_s, c.transition_s,
                                    c.amplitude, c.shift_channels, c.drift, c.shuffled ? "shuffled" : "protocol",
                                    c.seed, c.day, static_cast<double>(n_samples) / c.sample_rate_hz));
    });
  }
  SourceInfo info;
  info.description = fmt::format("synthetic {} channels at {} Hz, days {}..{}, {} s each", g.n_channels,
                                 g.sample_rate_hz, g.day, g.day + cfg.days - 1,
                                 static_cast<double>(n_samples) / g.sample_rate_hz);
  info.n_channels = g.n_channels;
  info.sample_rate_hz = g.sample_rate_hz;
  return std::make_unique<detail::ListSource>(std::move(info), std::move(loaders));
}

}  // namespace myoflow::ingest
