#pragma once
// The filter stage's work on its stream of SampleBlocks, without the transport: what
// myoflow-filter runs per block, and what the tests drive with hand-made blocks.
//
//   BlockFilter bf([&](double rate_hz) { return butterworth_bandpass_sos(cfg, rate_hz); });
//   const auto r = bf.process(*in_block, in.counters().seq.gaps(), *out_loan);
//   if (r.outcome == BlockFilter::Outcome::refused) { in.refuse(); /* log r.reason once */ }
//
// One StreamingFilter, designed by `design` for the stream's format (channels, rate) at its first
// block and redesigned when the format changes mid-stream (counted in redesigns()). Its state is
// carried across blocks and reset where the samples do not continue the previous block: a new
// recording, a jump in first_sample_index, a seq gap, or a refused block before this one.
//
// Refused, never filtered (nothing of the block reaches the output and the state is reset, so no
// NaN is kept): a block check_block() faults (channels, samples, rate, a NaN/Inf sample); a
// format `design` cannot serve (e.g. a band edge above the new rate's Nyquist frequency: the
// stream's blocks are refused until the format changes again); and a block whose filtered output
// is not finite (a finite input that overflows float32 once filtered).
//
// Allocation: at a format change (the filter is designed) and in a refusal's reason; none per
// ordinary block. Not thread-safe.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "myoflow/filter/block_check.hpp"
#include "myoflow/filter/sos.hpp"
#include "myoflow/filter/streaming_filter.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::filter {

class BlockFilter {
 public:
  /// The sections for a sample rate; may throw myoflow::Error for a rate it cannot serve.
  using Design = std::function<Sos(double sample_rate_hz)>;
  explicit BlockFilter(Design design);

  enum class Outcome { filtered, refused };
  struct Result {
    Outcome outcome = Outcome::filtered;
    BlockFault fault = BlockFault::none;  // refused: the input's fault, or non_finite for the output
    bool reset = false;                   // filtered: the state was reset before this block
    bool redesigned = false;              // filtered: the format changed, the filter was designed anew
    std::string reason;                   // refused: one line for the log
  };

  /// Filters in into out: writes out's n_channels, n_samples, sample_rate_hz, first_sample_index
  /// and data (not its header). gaps: the input's seq gap count so far; a change resets the state.
  Result process(const msg::SampleBlock& in, std::uint64_t gaps, msg::SampleBlock& out);

  std::uint64_t resets() const noexcept { return resets_; }
  std::uint64_t redesigns() const noexcept { return redesigns_; }
  std::uint64_t refused() const noexcept { return refused_; }
  std::uint32_t channels() const noexcept { return channels_; }  // of the current format; 0 before any
  double sample_rate_hz() const noexcept { return rate_; }

 private:
  Result refuse(BlockFault fault, std::string reason);

  Design design_;
  std::optional<StreamingFilter> filter_;
  std::uint32_t channels_ = 0, recording_ = 0;
  double rate_ = 0;
  bool usable_ = false;       // the current format has a filter
  bool continues_ = false;    // the next block may continue the state
  std::uint64_t next_sample_ = 0, gaps_ = 0;
  std::uint64_t resets_ = 0, redesigns_ = 0, refused_ = 0;
};

}  // namespace myoflow::filter
