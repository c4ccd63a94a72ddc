#pragma once
// The streaming mode (DESIGN section 5): one causal SOS cascade per channel over the continuous
// signal, its state carried from block to block, so a block boundary changes nothing: any
// split of a stream into blocks gives the same output, bit for bit, as filtering it in one go.
// This is scipy.signal.sosfilt with its `zi` carried between calls, with sosfilt's operations
// in sosfilt's order (transposed direct form II per section, in double): given the same
// sections, the output is sosfilt's bit for bit.
//
//   StreamingFilter f(concat(butterworth_bandpass_sos({}, 1000.0), notch_sos(50.0, 30.0, 1000.0)), 10);
//   f.process(&raw.data[0][0], msg::max_block_samples, &filtered.data[0][0], msg::max_block_samples,
//             raw.n_channels, raw.n_samples);   // per SampleBlock; f.reset() on a gap
//
// Units: the output has the units of the input (the filters designed here have unit pass-band
// gain). Buffers are [channel][sample] rows, `stride` elements apart (a SampleBlock's data is
// rows of msg::max_block_samples); the caller owns them.
//
// State: per channel and section, the two delays of the transposed direct form II, zero at
// construction. reset() zeroes it: call it after a sequence gap or at a recording boundary, so
// the samples before the gap do not ring into those after it. A NaN or infinite input poisons
// that channel's state until reset().
//
// Allocation: only in the constructor. process() and reset() neither allocate nor throw.
// Not thread-safe: one instance per stream, used by one thread at a time.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "myoflow/filter/sos.hpp"

namespace myoflow::filter {

class StreamingFilter {
 public:
  /// Takes the sections and sizes the state for n_channels. Throws myoflow::Error(Exit::usage) if
  /// n_channels is 0, a section's a0 is not 1, or a coefficient is not finite. No sections is
  /// the identity (the output is a copy of the input).
  StreamingFilter(Sos sos, std::uint32_t n_channels);

  /// Filters n_samples of the first n_channels channels and advances their state.
  /// in:  [channel][sample], row c at in + c * in_stride, n_samples valid values per row.
  /// out: [channel][sample], row c at out + c * out_stride. out may equal in (in place, same
  ///      stride); otherwise the two must not overlap.
  /// n_channels must not exceed channels(): rows past channels() are written as zeros and no
  /// state is touched for them (a debug build asserts). float buffers are filtered in double
  /// and rounded once, on output.
  void process(const float* in, std::size_t in_stride, float* out, std::size_t out_stride,
               std::uint32_t n_channels, std::uint32_t n_samples) noexcept;
  void process(const double* in, std::size_t in_stride, double* out, std::size_t out_stride,
               std::uint32_t n_channels, std::uint32_t n_samples) noexcept;

  /// Zeroes the state of every channel: the next sample is filtered as if it were the first.
  void reset() noexcept;

  std::uint32_t channels() const noexcept { return n_channels_; }
  const Sos& sos() const noexcept { return sos_; }

  /// The two delays {z0, z1} of one section of one channel, in scipy's sosfilt `zi` convention
  /// (zi[section][k] of that channel); {0, 0} for a channel or section that does not exist.
  /// For checks and for inspecting a running filter.
  std::array<double, 2> state(std::uint32_t channel, std::size_t section) const noexcept;

 private:
  template <class T>
  void process_impl(const T* in, std::size_t in_stride, T* out, std::size_t out_stride,
                    std::uint32_t n_channels, std::uint32_t n_samples) noexcept;

  Sos sos_;
  std::vector<double> coeffs_;  // [section][b0 b1 b2 a1 a2]
  std::vector<double> state_;   // [channel][section][z0 z1]
  std::uint32_t n_channels_;
};

}  // namespace myoflow::filter
