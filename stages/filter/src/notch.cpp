#include "myoflow/filter/notch.hpp"

#include <cmath>
#include <numbers>

#include "myoflow/runtime/error.hpp"

namespace myoflow::filter {

Sos notch_sos(double f0_hz, double quality, double sample_rate_hz) {
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz <= 0.0)
    throw Error(Exit::usage, "notch: sample rate {} Hz must be a positive number", sample_rate_hz);
  if (!std::isfinite(f0_hz) || f0_hz <= 0.0 || f0_hz >= sample_rate_hz / 2.0)
    throw Error(Exit::usage, "notch: frequency {} Hz must lie between 0 Hz and the Nyquist frequency {} Hz", f0_hz,
                sample_rate_hz / 2.0);
  if (!std::isfinite(quality) || quality <= 0.0)
    throw Error(Exit::usage, "notch: quality {} must be a positive number (bandwidth = {} Hz / quality)", quality,
                f0_hz);

  // scipy.signal.iirnotch, operation for operation (Orfanidis, "Introduction to Signal
  // Processing", eqs. 11.3.4-11.3.7): -3 dB points at f0 -+ bandwidth / 2.
  const double w0 = 2.0 * f0_hz / sample_rate_hz * std::numbers::pi;  // rad/sample
  const double bw = 2.0 * f0_hz / sample_rate_hz / quality * std::numbers::pi;
  const double gb = 1.0 / std::sqrt(2.0);  // -3 dB
  const double beta = (std::sqrt(1.0 - gb * gb) / gb) * std::tan(bw / 2.0);
  const double gain = 1.0 / (1.0 + beta);
  const double cos_w0 = std::cos(w0);
  return Sos{{{gain * 1.0, gain * (-2.0 * cos_w0), gain * 1.0, 1.0, -2.0 * gain * cos_w0, 2.0 * gain - 1.0}}};
}

}  // namespace myoflow::filter
