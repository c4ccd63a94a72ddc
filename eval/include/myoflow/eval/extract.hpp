#pragma once
// The windows of a source in memory: ingest -> filter -> features in one process, with the same
// libraries and the same block cutting as the stage processes, so its numbers are the online
// path's, bit for bit (an integration test holds `myoflow extract`, which writes them, to that).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::eval {

struct ExtractOptions {
  std::string source;  // a source URI (docs/ingest.md)
  std::vector<std::string> sets = {"spectrogram"};
  std::vector<std::string> options;  // <set>.<key>=<value>
  std::vector<std::string> plugins;  // feature plug-in libraries to load first
  std::string filter = "streaming";  // streaming (the filter stage's) | reference (per window) | none
  double window_ms = 150, hop_ms = 50, block_ms = 10;
};

/// Per set, (windows x shape) float32 values, and per window its label and place.
struct Extracted {
  std::vector<std::string> set_names;
  std::vector<std::vector<std::size_t>> shapes;  // per set, one window's shape
  std::vector<std::vector<float>> values;        // per set
  std::vector<std::int32_t> labels;              // per window: the label of its centre sample
  std::vector<std::int32_t> windows;             // per window: session, recording, k, first sample
  std::string description;
  std::uint32_t n_channels = 0;
  double sample_rate_hz = 0, signal_s = 0, elapsed_s = 0;
  std::size_t recordings = 0;
};

/// Throws Error(usage) on a bad option, Error(data) on a source that changes format mid-way.
Extracted extract(const ExtractOptions& o);

}  // namespace myoflow::eval
