#pragma once
// What a reader may hand on, checked on every recording a fuzz target gets back: a recording that
// breaks one of these is silent bad data, a finding as much as a crash.

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "myoflow/ingest/recording.hpp"

namespace myoflow::fuzz {

inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz: recording invariant broken: %s\n", what);
    std::abort();
  }
}

inline void check_recording(const ingest::Recording& r) {
  require(r.n_channels > 0, "n_channels > 0");
  require(r.samples.size() % r.n_channels == 0, "samples fill whole rows");
  require(r.n_samples() > 0, "at least one sample");
  require(r.labels.size() == r.n_samples(), "one label per sample");
  require(r.sample_rate_hz > 0 && std::isfinite(r.sample_rate_hz), "a positive, finite rate");
  for (float v : r.samples) require(std::isfinite(v), "every sample finite");
  for (auto l : r.labels) require(l >= -1, "labels >= -1");
}

}  // namespace myoflow::fuzz
