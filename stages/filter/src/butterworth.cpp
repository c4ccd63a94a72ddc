#include "myoflow/filter/butterworth.hpp"

#include <cmath>
#include <numbers>

#include "myoflow/runtime/error.hpp"
#include "zpk.hpp"

namespace myoflow::filter {
namespace {

void validate(const BandpassConfig& cfg, double sample_rate_hz) {
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz <= 0.0)
    throw Error(Exit::usage, "butterworth band-pass: sample rate {} Hz must be a positive number", sample_rate_hz);
  if (cfg.order < 1 || cfg.order > max_butterworth_order)
    throw Error(Exit::usage, "butterworth band-pass: order {} must be between 1 and {}", cfg.order,
                max_butterworth_order);
  if (!std::isfinite(cfg.low_hz) || !std::isfinite(cfg.high_hz))
    throw Error(Exit::usage, "butterworth band-pass: edges {} Hz and {} Hz must be finite", cfg.low_hz, cfg.high_hz);
  if (cfg.low_hz <= 0.0)
    throw Error(Exit::usage, "butterworth band-pass: low edge {} Hz must be above 0 Hz", cfg.low_hz);
  if (cfg.low_hz >= cfg.high_hz)
    throw Error(Exit::usage, "butterworth band-pass: low edge {} Hz must be below the high edge {} Hz", cfg.low_hz,
                cfg.high_hz);
  if (cfg.high_hz >= sample_rate_hz / 2.0)
    throw Error(Exit::usage,
                "butterworth band-pass: high edge {} Hz must be below the Nyquist frequency {} Hz (sample rate {} Hz)",
                cfg.high_hz, sample_rate_hz / 2.0, sample_rate_hz);
}

// scipy.signal.iirfilter(order, [low, high], btype='bandpass', ftype='butter', fs=fs), as zpk.
detail::Zpk design(const BandpassConfig& cfg, double sample_rate_hz) {
  validate(cfg, sample_rate_hz);
  // Edges as fractions of Nyquist, then pre-warped on the fs = 2 scale the design works in.
  const double fs = 2.0;
  const auto warp = [&](double edge_hz) {
    const double wn = 2.0 * edge_hz / sample_rate_hz;
    return 2.0 * fs * std::tan(std::numbers::pi * wn / fs);
  };
  const double w_low = warp(cfg.low_hz), w_high = warp(cfg.high_hz);
  const double bw = w_high - w_low;
  const double wo = std::sqrt(w_low * w_high);
  const detail::Zpk analog = detail::lowpass_to_bandpass(detail::butterworth_prototype(cfg.order), wo, bw);
  return detail::bilinear(analog, fs);
}

}  // namespace

Sos butterworth_bandpass_sos(const BandpassConfig& cfg, double sample_rate_hz) {
  return detail::to_sos(design(cfg, sample_rate_hz));
}

TransferFunction butterworth_bandpass_ba(const BandpassConfig& cfg, double sample_rate_hz) {
  return detail::to_tf(design(cfg, sample_rate_hz));
}

}  // namespace myoflow::filter
