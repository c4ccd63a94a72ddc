#pragma once
// The reference mode (DESIGN section 5, reference section 1.2): what the authors' code does,
// so that models and numbers can be compared with the paper. Each channel of each window is
// filtered on its own, from zero state, with the (b, a) filter, as scipy.signal.lfilter(b, a, x)
// computes it: transposed direct form II, in double, b and a divided by a[0] first, the shorter
// of the two padded with zeros. Every window therefore starts with the filter's start-up
// transient, and a sample shared by overlapping windows is filtered differently in each.
//
//   const ReferenceFilter f(butterworth_bandpass_ba({}, 1000.0), 10, 150);
//   f.apply(window, filtered);   // float raw counts [10][150] in, double [10][150] out
//
// Units: the output has the units of the input. Buffers are [channel][sample], row-major,
// n_channels x n_samples, contiguous; the caller owns them.
//
// State: none is kept. Each call starts every channel from rest, so calls are independent.
// Allocation: only in the constructor. apply() neither allocates nor throws, and is const:
// one instance may serve several threads at once.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "myoflow/filter/transfer_function.hpp"

namespace myoflow::filter {

class ReferenceFilter {
 public:
  /// Largest filter order accepted (the delays of one channel live on the stack in apply()).
  static constexpr std::size_t max_order = 64;

  /// Takes the coefficients for windows of n_channels x n_samples. Throws myoflow::Error(Exit::usage)
  /// if b or a is empty, a[0] is 0, a coefficient is not finite, the order exceeds max_order, or
  /// n_channels or n_samples is 0.
  ReferenceFilter(TransferFunction ba, std::uint32_t n_channels, std::uint32_t n_samples);

  /// Filters one window. in and out: [channel][sample], n_channels x n_samples. out may equal in.
  void apply(const double* in, double* out) const noexcept;
  /// The same from float input (raw counts as the authors' parser produces them); arithmetic
  /// and output in double.
  void apply(const float* in, double* out) const noexcept;

  std::uint32_t channels() const noexcept { return n_channels_; }
  std::uint32_t samples() const noexcept { return n_samples_; }
  /// The coefficients as applied: divided by a[0], both of length order() + 1.
  const TransferFunction& ba() const noexcept { return ba_; }
  std::size_t order() const noexcept { return ba_.a.size() - 1; }

 private:
  template <class T> void apply_impl(const T* in, double* out) const noexcept;

  TransferFunction ba_;
  std::uint32_t n_channels_;
  std::uint32_t n_samples_;
};

}  // namespace myoflow::filter
