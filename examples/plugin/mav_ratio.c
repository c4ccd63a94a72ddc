/* An example myoflow feature plug-in, in plain C: "mav_ratio", each channel's mean absolute
 * value divided by the mean of all channels' MAV. The ratio cancels a gain common to every
 * electrode (a drier skin, a looser band on another day), which the raw MAV does not.
 * Output: one value per channel, shape {n_channels}. An all-zero window has no ratio: every
 * value is then 1 (each channel is an equal share of nothing), which the documentation says.
 *
 * Build against an installed myoflow:   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix>
 * Use in a graph or with extract:       plugin=<path>/libmyoflow_feature_mav_ratio.so sets=mav_ratio
 */
#include <math.h>
#include <stddef.h>
#include <myoflow/features/plugin.h>

static int shape(uint32_t n_channels, uint32_t window_samples, double sample_rate_hz, uint32_t dims[3]) {
  (void)sample_rate_hz;
  if (n_channels < 1 || window_samples < 1) return -1;
  dims[0] = n_channels;
  return 1;
}

static int compute(const double* window, uint32_t n_channels, uint32_t window_samples, double sample_rate_hz,
                   double* out, uint32_t capacity) {
  (void)sample_rate_hz;
  if (capacity < n_channels) return -1;
  double total = 0.0;
  for (uint32_t c = 0; c < n_channels; ++c) {
    double sum = 0.0;
    for (uint32_t s = 0; s < window_samples; ++s) sum += fabs(window[(size_t)c * window_samples + s]);
    out[c] = sum / window_samples;
    total += out[c];
  }
  const double mean = total / n_channels;
  for (uint32_t c = 0; c < n_channels; ++c) out[c] = mean > 0.0 ? out[c] / mean : 1.0;
  return (int)n_channels;
}

static const myoflow_feature mav_ratio = {
    MYOFLOW_FEATURE_ABI, "mav_ratio", "each channel's MAV over the mean MAV of all channels (gain-free)", 0,
    shape, compute};

int myoflow_register_features(myoflow_registry* registry) { return registry->add(registry, &mav_ratio); }
