#include "myoflow/features/windower.hpp"

#include "myoflow/runtime/error.hpp"

namespace myoflow::features {

Windower::Windower(const WindowConfig& cfg, std::uint32_t n_channels, double sample_rate_hz)
    : cfg_(cfg), n_channels_(n_channels), sample_rate_hz_(sample_rate_hz) {
  if (cfg.length < 2 || cfg.hop < 1)
    throw Error(Exit::usage, "windows of {} samples with a hop of {} are not possible", cfg.length, cfg.hop);
  if (n_channels < 1) throw Error(Exit::usage, "a window needs at least one channel");
  ring_.assign(std::size_t{n_channels} * cfg.length, 0.0);
  labels_.assign(cfg.length, -1);
  window_.assign(ring_.size(), 0.0);
}

void Windower::reset() noexcept {
  started_ = false;
  seen_ = 0;
  k_ = 0;
}

bool Windower::begin_block(std::uint32_t recording_id, std::uint64_t first_sample) noexcept {
  const bool continues = started_ && recording_id == recording_ && first_sample == next_sample_;
  const bool gap = started_ && recording_id == recording_ && first_sample != next_sample_;
  if (!continues) {
    reset();
    started_ = true;
    recording_ = recording_id;
    origin_ = first_sample;  // a recording entered in the middle, or resumed after a gap
  }
  next_sample_ = first_sample;
  return !gap;
}

void Windower::append(const float* sample, std::size_t stride, std::int32_t label) noexcept {
  const std::size_t slot = seen_ % cfg_.length;
  for (std::uint32_t c = 0; c < n_channels_; ++c)
    ring_[std::size_t{c} * cfg_.length + slot] = static_cast<double>(sample[c * stride]);
  labels_[slot] = label;
  ++seen_;
  ++next_sample_;
}

bool Windower::window_complete() noexcept {
  // Window k ends at sample hop*k + length - 1; it is complete once that sample is in.
  const std::uint64_t end = cfg_.hop * k_ + cfg_.length;
  if (seen_ != end) return false;
  const std::uint64_t start = end - cfg_.length;
  for (std::uint32_t c = 0; c < n_channels_; ++c) {
    const double* src = &ring_[std::size_t{c} * cfg_.length];
    double* dst = &window_[std::size_t{c} * cfg_.length];
    for (std::uint32_t s = 0; s < cfg_.length; ++s) dst[s] = src[(start + s) % cfg_.length];
  }
  centre_label_ = labels_[(start + cfg_.length / 2) % cfg_.length];
  ++k_;
  return true;
}

}  // namespace myoflow::features
