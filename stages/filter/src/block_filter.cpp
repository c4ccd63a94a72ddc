#include "myoflow/filter/block_filter.hpp"

#include <exception>

#include <fmt/format.h>

namespace myoflow::filter {

BlockFilter::BlockFilter(Design design) : design_(std::move(design)) {}

BlockFilter::Result BlockFilter::refuse(BlockFault fault, std::string reason) {
  ++refused_;
  continues_ = false;  // what follows a refused block does not continue the state
  Result r;
  r.outcome = Outcome::refused;
  r.fault = fault;
  r.reason = std::move(reason);
  return r;
}

BlockFilter::Result BlockFilter::process(const msg::SampleBlock& in, std::uint64_t gaps, msg::SampleBlock& out) {
  if (const BlockCheck c = check_block(in); !c.ok()) return refuse(c.fault, describe(c, in));
  Result r;
  if (in.n_channels != channels_ || in.sample_rate_hz != rate_) {
    r.redesigned = channels_ != 0;
    if (r.redesigned) ++redesigns_;
    channels_ = in.n_channels;
    rate_ = in.sample_rate_hz;
    filter_.reset();
    usable_ = false;
    continues_ = false;
    try {
      filter_.emplace(design_(rate_), channels_);
      usable_ = true;
    } catch (const std::exception& e) {
      return refuse(BlockFault::rate, fmt::format("block seq {} of stream {}: {} channels at {} Hz cannot be filtered: {}",
                                                  in.hdr.seq, in.hdr.stream_id, channels_, rate_, e.what()));
    }
  } else if (!usable_) {
    return refuse(BlockFault::rate, fmt::format("block seq {} of stream {}: {} channels at {} Hz cannot be filtered (see "
                                                "the first refusal of this format)", in.hdr.seq, in.hdr.stream_id,
                                                channels_, rate_));
  } else if (!continues_ || in.hdr.recording_id != recording_ || in.first_sample_index != next_sample_ || gaps != gaps_) {
    filter_->reset();  // the samples do not continue the previous block: no state to carry
    ++resets_;
    r.reset = true;
  }
  recording_ = in.hdr.recording_id;
  next_sample_ = in.first_sample_index + in.n_samples;
  gaps_ = gaps;
  out.n_channels = channels_;
  out.n_samples = in.n_samples;
  out.sample_rate_hz = rate_;
  out.first_sample_index = in.first_sample_index;
  filter_->process(&in.data[0][0], msg::max_block_samples, &out.data[0][0], msg::max_block_samples, channels_,
                   in.n_samples);
  std::uint32_t c = 0, s = 0;
  if (!all_finite(&out.data[0][0], msg::max_block_samples, channels_, in.n_samples, &c, &s)) {
    filter_->reset();
    return refuse(BlockFault::non_finite,
                  fmt::format("block seq {} of stream {} (recording {}, samples from {}): filtered sample {} of channel {} "
                              "is not finite (input {}: beyond what float32 holds once filtered)",
                              in.hdr.seq, in.hdr.stream_id, in.hdr.recording_id, in.first_sample_index, s, c,
                              static_cast<double>(in.data[c][s])));
  }
  continues_ = true;
  return r;
}

}  // namespace myoflow::filter
