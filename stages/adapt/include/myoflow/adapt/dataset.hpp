#pragma once
// What training and adaptation read: windows already turned into a network's input (a feature
// vector or a spectrogram), in time order, each with the recording it came from.
//
//   Examples  x (n, example_size) row-major float32 + recording id per window: unlabeled data
//   Dataset   Examples + one label per window (ground truth, or pseudo-labels)
//
// Every adaptation method takes its target as `const Examples&`: a Dataset passed there is
// sliced to its windows, so no adaptation path can read a target label (a test scrambles
// them and checks the adapted model is identical).
//
// Recording ids mark sequence boundaries for the pseudo-labellers (windows never cross a
// recording; consecutive windows of one recording are 50 ms apart). No allocation beyond the
// containers' own; values are copied, never shared.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace myoflow::adapt {

struct Examples {
  std::size_t example_size = 0;          // values per window (385 TSD values, 4*10*24 spectrogram)
  std::vector<float> x;                  // (size(), example_size) row-major
  std::vector<std::int32_t> recording;   // one per window

  std::size_t size() const noexcept { return recording.size(); }
  const float* example(std::size_t i) const noexcept { return x.data() + i * example_size; }
};

struct Dataset : Examples {
  std::vector<std::int32_t> y;  // one per window, in [0, classes)
};

/// Throws Error(Exit::data) naming `what` when sizes disagree, a value is not finite, or (Dataset)
/// a label is outside [0, classes).
void check(const Examples& e, const char* what);
void check(const Dataset& d, std::size_t classes, const char* what);

/// The windows at `indices`, in that order.
Examples select(const Examples& e, std::span<const std::size_t> indices);
Dataset select(const Dataset& d, std::span<const std::size_t> indices);
/// a then b; both must have the same example_size (Error(usage) otherwise).
Dataset concat(const Dataset& a, const Dataset& b);
/// Windows with y >= 0 only (pseudo-labellers mark dropped windows with -1).
Dataset kept(const Examples& e, std::span<const std::int32_t> labels);

/// Sequence boundaries [0, ..., n] where the recording id changes (relabel::check_offsets form).
std::vector<std::size_t> recording_offsets(const Examples& e);

}  // namespace myoflow::adapt
