// The `spectrogram` feature set (reference section 1.3) and the FFTW batch it runs on.
//
//   auto s = builtin_registry().create("spectrogram", {10, 150, 1000.0}, {"frame_samples=48", "hop_samples=34"});

#include "myoflow/features/spectrogram.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "myoflow/features/registry.hpp"
#include "myoflow/runtime/error.hpp"
#include "spectrogram_fftw.hpp"

namespace myoflow::features {

// ---- detail::RealDftBatch ------------------------------------------------------------------

namespace detail {

RealDftBatch::RealDftBatch(std::uint32_t length, std::uint32_t count) : length_(length), count_(count) {
  constexpr auto int_max = static_cast<std::uint64_t>(std::numeric_limits<int>::max());
  if (length < 1 || count < 1 || std::uint64_t{length} * count > int_max)
    throw Error(Exit::usage, "cannot plan {} real DFTs of {} points", count, length);
  const std::size_t n_in = std::size_t{length} * count;
  const std::size_t n_out = std::size_t{n_bins()} * count;
  const int n[1] = {static_cast<int>(length)};

  std::lock_guard lock(fftw_planner_mutex());
  in_ = fftw_alloc_real(n_in);
  out_ = fftw_alloc_complex(n_out);
  if (in_ != nullptr && out_ != nullptr)
    plan_ = fftw_plan_many_dft_r2c(1, n, static_cast<int>(count),               //
                                   in_, nullptr, 1, static_cast<int>(length),    // [transform][n]
                                   out_, nullptr, 1, static_cast<int>(n_bins()),  // [transform][k]
                                   FFTW_ESTIMATE);
  if (plan_ == nullptr) {
    fftw_free(out_);
    fftw_free(in_);
    throw Error(Exit::software, "FFTW could not plan {} real DFTs of {} points", count, length);
  }
  // The input is the caller's to fill; start from zeros rather than whatever was there.
  for (std::size_t i = 0; i < n_in; ++i) in_[i] = 0.0;
}

RealDftBatch::~RealDftBatch() {
  std::lock_guard lock(fftw_planner_mutex());
  fftw_destroy_plan(plan_);
  fftw_free(out_);
  fftw_free(in_);
}

}  // namespace detail

// ---- Spectrogram ---------------------------------------------------------------------------

namespace {

SpectrogramConfig checked(const FeatureConfig& cfg, const SpectrogramConfig& sc) {
  if (cfg.n_channels < 1)
    throw Error(Exit::usage, "spectrogram: windows of {} channels are not possible", cfg.n_channels);
  if (!std::isfinite(cfg.sample_rate_hz) || !(cfg.sample_rate_hz > 0))
    throw Error(Exit::usage, "spectrogram: sample rate {} Hz is not a positive number", cfg.sample_rate_hz);
  if (sc.frame_samples < 2 || sc.frame_samples > cfg.n_samples)
    throw Error(Exit::usage, "spectrogram: frame_samples={} must be 2 .. the window length {}", sc.frame_samples,
                cfg.n_samples);
  if (sc.hop_samples < 1) throw Error(Exit::usage, "spectrogram: hop_samples={} must be at least 1", sc.hop_samples);
  const std::uint64_t n_frames = (cfg.n_samples - sc.frame_samples) / sc.hop_samples + 1;
  constexpr auto int_max = static_cast<std::uint64_t>(std::numeric_limits<int>::max());
  if (std::uint64_t{cfg.n_channels} * n_frames * sc.frame_samples > int_max)
    throw Error(Exit::usage, "spectrogram: {} channels x {} frames of {} samples is more than FFTW plans at once",
                cfg.n_channels, n_frames, sc.frame_samples);
  return sc;
}

}  // namespace

Spectrogram::Spectrogram(const FeatureConfig& cfg, const SpectrogramConfig& sc)
    : n_channels_(cfg.n_channels),
      n_samples_(cfg.n_samples),
      sample_rate_hz_(cfg.sample_rate_hz),
      sc_(checked(cfg, sc)),
      n_frames_((n_samples_ - sc_.frame_samples) / sc_.hop_samples + 1),
      n_bins_(sc_.frame_samples / 2),
      scale_(0.0),
      window_(sc_.frame_samples) {
  // Periodic ("DFT-even") Hann, as scipy.signal.get_window('hann', L) gives it.
  const double length = static_cast<double>(sc_.frame_samples);
  double sum_w2 = 0.0;
  for (std::uint32_t n = 0; n < sc_.frame_samples; ++n) {
    window_[n] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(n) / length);
    sum_w2 += window_[n] * window_[n];
  }
  // scipy: scale = 1 / (fs * sum w^2) for the density, its square root for magnitudes.
  scale_ = std::sqrt(1.0 / (sample_rate_hz_ * sum_w2));
  dft_ = std::make_unique<detail::RealDftBatch>(sc_.frame_samples, n_channels_ * n_frames_);
}

Spectrogram::~Spectrogram() = default;

double Spectrogram::bin_hz(std::uint32_t b) const noexcept {
  return static_cast<double>(b + 1) * sample_rate_hz_ / static_cast<double>(sc_.frame_samples);
}

double Spectrogram::frame_centre_s(std::uint32_t f) const noexcept {
  return (static_cast<double>(sc_.frame_samples) / 2.0 + static_cast<double>(f) * sc_.hop_samples) / sample_rate_hz_;
}

std::uint32_t Spectrogram::compute(const WindowView& w, double* out) noexcept {
  const std::uint32_t n_out = shape().size();
  if (w.data == nullptr || w.n_channels != n_channels_ || w.n_samples != n_samples_) {
    for (std::uint32_t i = 0; i < n_out; ++i) out[i] = 0.0;
    return n_out;
  }
  const std::uint32_t length = sc_.frame_samples;
  const double inv_length = 1.0 / static_cast<double>(length);

  // Frames into the DFT input, [channel][frame][n]: mean removed (scipy's detrend='constant',
  // before the window), then windowed.
  double* in = dft_->input();
  for (std::uint32_t c = 0; c < n_channels_; ++c) {
    for (std::uint32_t f = 0; f < n_frames_; ++f) {
      const double* x = w.channel(c) + std::size_t{f} * sc_.hop_samples;
      double sum = 0.0;
      for (std::uint32_t n = 0; n < length; ++n) sum += x[n];
      const double mean = sum * inv_length;
      double* frame = in + (std::size_t{c} * n_frames_ + f) * length;
      for (std::uint32_t n = 0; n < length; ++n) frame[n] = (x[n] - mean) * window_[n];
    }
  }

  dft_->execute();

  // |X_k| for k = 1 .. n_bins into [frame][channel][bin]; the DFT output is [channel][frame][k].
  const fftw_complex* spectrum = dft_->output();
  const std::uint32_t dft_bins = dft_->n_bins();
  std::uint32_t undefined = 0;
  for (std::uint32_t c = 0; c < n_channels_; ++c) {
    for (std::uint32_t f = 0; f < n_frames_; ++f) {
      const fftw_complex* X = spectrum + (std::size_t{c} * n_frames_ + f) * dft_bins;
      double* row = out + (std::size_t{f} * n_channels_ + c) * n_bins_;
      for (std::uint32_t b = 0; b < n_bins_; ++b) {
        const double re = X[b + 1][0];
        const double im = X[b + 1][1];
        double v = std::sqrt(re * re + im * im) * scale_;
        if (!std::isfinite(v)) {
          v = 0.0;
          ++undefined;
        }
        row[b] = v;
      }
    }
  }
  return undefined;
}

// ---- registration --------------------------------------------------------------------------

void register_spectrogram(Registry& r) {
  const SpectrogramConfig defaults;
  r.add({"spectrogram",
         "per-channel STFT magnitude |X_k|/sqrt(fs*sum w^2), periodic Hann, frame mean removed, DC dropped: "
         "[frame][channel][frequency] (SCADANN ConvNet input)",
         {{"frame_samples", std::to_string(defaults.frame_samples),
           "frame and DFT length in samples (scipy nperseg), 2 .. window length; bins = frame_samples/2"},
          {"hop_samples", std::to_string(defaults.hop_samples),
           "samples from one frame start to the next (nperseg - noverlap), >= 1; "
           "frames = (window_samples - frame_samples)/hop_samples + 1"}},
         [](const FeatureConfig& cfg, const runtime::Params& p) -> std::unique_ptr<FeatureSet> {
           // Range of the integer type only; Spectrogram checks the values against the window.
           const auto samples = [&p](const char* key) {
             const std::int64_t v = p.integer(key);
             if (v < 0 || v > std::numeric_limits<std::uint32_t>::max())
               throw Error(Exit::usage, "spectrogram: {}={} is not a sample count", key, v);
             return static_cast<std::uint32_t>(v);
           };
           return std::make_unique<Spectrogram>(cfg, SpectrogramConfig{samples("frame_samples"), samples("hop_samples")});
         }});
}

}  // namespace myoflow::features
