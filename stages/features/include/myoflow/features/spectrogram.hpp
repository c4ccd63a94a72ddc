#pragma once
// The SCADANN spectrogram example (reference section 1.3): for each channel, frames of
// `frame_samples` starting every `hop_samples`, each frame's own mean removed, multiplied by a
// periodic Hann window w[n] = 0.5 - 0.5 cos(2 pi n / frame_samples), DFT'd, and
//
//   S[frame][channel][k - 1] = |X_k| / sqrt(fs * sum_n w[n]^2),   k = 1 .. frame_samples / 2
//
// i.e. scipy.signal.spectrogram(x, fs, nperseg=frame, noverlap=frame-hop, window='hann',
// scaling='density', mode='magnitude') with the DC bin dropped (the last bin is Nyquist for an
// even frame). No one-sided doubling, no squaring, no log, no normalisation.
//
// Shape: {n_frames, n_channels, n_bins}, row-major [frame][channel][frequency], with
// n_frames = (n_samples - frame_samples) / hop_samples + 1 (trailing samples that do not fill
// a frame are ignored) and n_bins = frame_samples / 2. The defaults give 4 x 10 x 24 for
// 10 channels x 150 samples at 1000 Hz; any channel count works.
//
// Units: the input's units / sqrt(Hz) (raw ADC counts after the band-pass in the pipeline).
// Ownership and threads: the FFTW plan and its aligned buffers are made once, in the
// constructor (under the process-wide FFTW planner lock); compute() neither allocates, locks
// nor throws. One instance per thread; separate instances may compute concurrently.
// Stand-ins: a non-finite input makes the values it reaches non-finite; they are written as 0
// and counted. A window of another channel count or length gives all zeros, all counted.
//
//   Spectrogram s({10, 150, 1000.0});               // frame 48, hop 34
//   std::vector<double> out(s.shape().size());      // 960
//   s.compute(window, out.data());

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "myoflow/features/feature_set.hpp"

namespace myoflow::features {

namespace detail {
class RealDftBatch;
}

struct SpectrogramConfig {
  std::uint32_t frame_samples = 48;  // DFT length and frame length (scipy's nperseg), >= 2
  std::uint32_t hop_samples = 34;    // frame start to frame start (nperseg - noverlap), >= 1
};

class Spectrogram final : public FeatureSet {
 public:
  /// Throws Error(usage) if the frame is shorter than 2 samples or longer than the window, the
  /// hop is 0, there is no channel, or the sample rate is not a positive finite number.
  explicit Spectrogram(const FeatureConfig& cfg, const SpectrogramConfig& sc = {});
  ~Spectrogram() override;
  Spectrogram(const Spectrogram&) = delete;
  Spectrogram& operator=(const Spectrogram&) = delete;

  Shape shape() const noexcept override { return {3, {n_frames_, n_channels_, n_bins_}}; }
  /// Writes shape().size() values to out; returns how many were replaced by the stand-in 0.
  /// `window.sample_rate_hz` is not consulted: the rate given at construction applies.
  std::uint32_t compute(const WindowView& window, double* out) noexcept override;

  std::uint32_t n_frames() const noexcept { return n_frames_; }
  std::uint32_t n_bins() const noexcept { return n_bins_; }
  /// Centre frequency of output bin b (0-based, DFT bin k = b + 1), in Hz.
  double bin_hz(std::uint32_t b) const noexcept;
  /// Centre of frame f within the window, in seconds (scipy's segment times).
  double frame_centre_s(std::uint32_t f) const noexcept;
  /// The periodic Hann window, frame_samples values.
  std::span<const double> window() const noexcept { return window_; }

 private:
  std::uint32_t n_channels_;
  std::uint32_t n_samples_;
  double sample_rate_hz_;
  SpectrogramConfig sc_;
  std::uint32_t n_frames_;
  std::uint32_t n_bins_;
  double scale_;                         // 1 / sqrt(fs * sum w^2)
  std::vector<double> window_;           // [n], frame_samples
  std::unique_ptr<detail::RealDftBatch> dft_;  // n_channels x n_frames transforms, [channel][frame]
};

}  // namespace myoflow::features
