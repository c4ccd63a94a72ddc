#pragma once
// Group delay of a filter in second-order sections: how long a narrow-band component at f is
// delayed by the filter, tau(f) = -d(phase)/d(omega), in samples (divide by the sample rate for
// seconds). For a causal filter this is the "algorithmic" delay it adds to the signal, apart from
// any compute time.
//
// Computed exactly, not by differencing an unwrapped phase: for a polynomial
// P(z) = sum_k p_k z^-k on the unit circle z = e^{j w},
//   tau_P(w) = Re( sum_k k p_k e^{-j w k} / sum_k p_k e^{-j w k} ),
// and a section b/a delays by tau_b - tau_a; a cascade by the sum over its sections (this is
// the formula scipy.signal.group_delay uses for one b/a pair). At a zero on the unit circle
// (e.g. a band-pass's zeros at DC and Nyquist) the group delay is undefined; the functions
// return NaN there, so ask within the passband.
//
// Pure functions; thread-safe; no allocation.

#include "myoflow/filter/sos.hpp"

namespace myoflow::filter {

/// Group delay of sos at f_hz for sample rate fs_hz, in samples; NaN at a zero on the unit circle.
double group_delay_samples(const Sos& sos, double f_hz, double fs_hz) noexcept;

/// Summary over [low_hz, high_hz]: the mean over `points` equally spaced frequencies (ends
/// included), the smallest and the largest value among them, in samples. points >= 2.
struct GroupDelayRange {
  double mean = 0, min = 0, max = 0;
};
GroupDelayRange group_delay_over(const Sos& sos, double low_hz, double high_hz, double fs_hz, int points = 512) noexcept;

}  // namespace myoflow::filter
