/* myoflow feature plug-in ABI (C). A plug-in is a shared library exporting exactly one symbol,
 * myoflow_register_features, which adds its feature sets through the registry's add function.
 * Everything here is plain C with fixed-size types, so a plug-in may be built with any
 * compiler; it needs this header only, not the myoflow libraries.
 *
 *   static const myoflow_feature my_feature = { MYOFLOW_FEATURE_ABI, "mav2", "...", 0, shape, compute };
 *   int myoflow_register_features(myoflow_registry* r) { return r->add(r, &my_feature); }
 */
#ifndef MYOFLOW_FEATURES_PLUGIN_H
#define MYOFLOW_FEATURES_PLUGIN_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MYOFLOW_FEATURE_ABI 1u

typedef struct myoflow_feature {
  uint32_t abi;              /* MYOFLOW_FEATURE_ABI the plug-in was built with */
  const char* name;          /* lower-case, unique: "mav2" */
  const char* description;   /* one line */
  uint32_t reserved;         /* 0 */
  /* The output shape for windows of n_channels x window_samples at sample_rate_hz: writes
   * dims[0..n_dims) and returns n_dims (1..3), or a negative value if such windows are not
   * supported. Called once, at set-up. */
  int (*shape)(uint32_t n_channels, uint32_t window_samples, double sample_rate_hz, uint32_t dims[3]);
  /* window[c * window_samples + s]: channel c, sample s. Writes the values (row-major in the
   * shape) to out, at most capacity of them; returns how many were written, or negative on
   * error. Must not write NaN or Inf. Called for every window: no allocation, please. */
  int (*compute)(const double* window, uint32_t n_channels, uint32_t window_samples, double sample_rate_hz,
                 double* out, uint32_t capacity);
} myoflow_feature;

typedef struct myoflow_registry myoflow_registry;
struct myoflow_registry {
  uint32_t abi;  /* MYOFLOW_FEATURE_ABI of the host */
  void* host;    /* the host's, opaque */
  /* Registers a feature; returns 0, or negative (name taken, ABI mismatch). */
  int (*add)(myoflow_registry* self, const myoflow_feature* feature);
};

/* The one symbol a plug-in exports. Returns 0 on success. */
int myoflow_register_features(myoflow_registry* registry);

#ifdef __cplusplus
}
#endif

#endif /* MYOFLOW_FEATURES_PLUGIN_H */
