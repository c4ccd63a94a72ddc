#pragma once
// Cuts a stream of sample blocks into analysis windows exactly as the reference does:
// window k of a recording covers its samples [hop*k, hop*k + length) — no padding, the tail
// shorter than a window is dropped, and a window never spans two recordings (a new
// recording_id, or reset() after a seq gap, starts over at k = 0).
// Each window carries the label of its centre sample (sample length/2 of the window).
// Not thread-safe; one per stream. Allocates only in the constructor.

#include <cstdint>
#include <vector>

#include "myoflow/features/feature_set.hpp"

namespace myoflow::features {

struct WindowConfig {
  std::uint32_t length = 150;  // samples per window
  std::uint32_t hop = 50;      // samples between window starts
  std::uint32_t max_block = 64;  // the largest block push() will be given
};

struct WindowInfo {
  std::uint64_t recording_window;  // k
  std::uint64_t first_sample;      // hop * k in the recording (counted from the restart after a gap)
  std::int32_t label;              // of the centre sample; -1 if unknown
};

class Windower {
 public:
  Windower(const WindowConfig& cfg, std::uint32_t n_channels, double sample_rate_hz);  // throws Error

  /// Feeds n_samples of every channel (data[c * stride + s]) that start at first_sample of
  /// recording recording_id, all with one label; emit(const WindowView&, const WindowInfo&) is
  /// called for every window completed. A block that does not continue the previous one
  /// (another recording, or not at the next sample) restarts the windowing; push returns
  /// false in the second case, which is a gap in the samples.
  template <class Emit>
  bool push(const float* data, std::size_t stride, std::uint32_t n_samples, std::uint32_t recording_id,
            std::uint64_t first_sample, std::int32_t label, Emit&& emit) {
    const bool contiguous = begin_block(recording_id, first_sample);
    for (std::uint32_t s = 0; s < n_samples; ++s) {
      append(data + s, stride, label);
      if (window_complete()) emit(view(), info());
    }
    return contiguous;
  }
  void reset() noexcept;
  std::uint32_t n_channels() const noexcept { return n_channels_; }
  const WindowConfig& config() const noexcept { return cfg_; }

 private:
  bool begin_block(std::uint32_t recording_id, std::uint64_t first_sample) noexcept;
  void append(const float* sample, std::size_t stride, std::int32_t label) noexcept;
  bool window_complete() noexcept;
  WindowView view() const noexcept { return {window_.data(), n_channels_, cfg_.length, sample_rate_hz_}; }
  WindowInfo info() const noexcept { return {k_ - 1, origin_ + (k_ - 1) * cfg_.hop, centre_label_}; }

  WindowConfig cfg_;
  std::uint32_t n_channels_;
  double sample_rate_hz_;
  std::vector<double> ring_;          // [channel][length], circular in the sample index
  std::vector<std::int32_t> labels_;  // [length], circular
  std::vector<double> window_;        // [channel][length], the window handed to emit
  std::uint64_t seen_ = 0;            // samples of this recording seen
  std::uint64_t k_ = 0;               // windows emitted in this recording
  std::uint32_t recording_ = 0;
  std::uint64_t next_sample_ = 0;
  std::uint64_t origin_ = 0;          // recording sample at which windowing (re)started
  bool started_ = false;
  std::int32_t centre_label_ = -1;
};

}  // namespace myoflow::features
