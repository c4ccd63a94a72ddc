// myoflow-filter: the causal band-pass (and optional notch) of DESIGN section 1, streaming mode.
// One StreamingFilter over the continuous signal of each recording: the state is carried
// across blocks and reset where the samples are not continuous (a new recording, a seq gap).
//
//   myoflow-filter in=raw out=filtered low_hz=20 high_hz=495 order=4 notch_hz=50

#include <cstring>
#include <optional>

#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/notch.hpp"
#include "myoflow/filter/streaming_filter.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("in", "raw", "input topic of raw SampleBlocks", "in", "SampleBlock");
  auto out = port_params("out", "filtered", "output topic of filtered SampleBlocks", "out", "SampleBlock");
  s.insert(s.end(), out.begin(), out.end());
  s.insert(s.end(), {
                        {"low_hz", "20", "band-pass lower edge"},
                        {"high_hz", "495", "band-pass upper edge (below half the sample rate)"},
                        {"order", "4", "Butterworth design order (the band-pass has twice this order)"},
                        {"notch_hz", "0", "notch frequency (50 or 60 for mains); 0 = no notch"},
                        {"notch_q", "30", "quality factor of the notch"},
                        {"wait_for_subscribers_s", "0", "before reporting ready, wait this long for a subscriber on out"},
                    });
  return s;
}

filter::Sos design(const Params& p, double rate_hz) {
  filter::BandpassConfig bp;
  bp.low_hz = p.real("low_hz");
  bp.high_hz = p.real("high_hz");
  bp.order = static_cast<int>(p.integer("order"));
  filter::Sos sos = filter::butterworth_bandpass_sos(bp, rate_hz);
  if (const double notch = p.real("notch_hz"); notch > 0)
    sos = filter::concat(sos, filter::notch_sos(notch, p.real("notch_q"), rate_hz));
  return sos;
}

void run(Node& node) {
  const Params& p = node.params();
  // The edges can only be checked against a sample rate, which comes with the first block.
  if (p.integer("order") < 1) throw Error(Exit::usage, "order={} must be at least 1", p.integer("order"));
  auto in = node.subscriber<msg::SampleBlock>("in");
  auto out = node.publisher<msg::SampleBlock>("out");
  if (const double w = p.real("wait_for_subscribers_s"); w > 0 && !node.await_subscribers(out, w))
    log::warn("no subscriber on '{}' after {} s", p.str("out"), w);
  node.ready();

  std::optional<filter::StreamingFilter> f;
  double rate = 0;
  std::uint32_t channels = 0, recording = 0;
  std::uint64_t next_sample = 0, gaps_seen = 0, resets = 0;
  while (node.running()) {
    node.wait();
    while (auto b = in.take()) {
      const bool last = (b->hdr.flags & msg::flag_end_of_stream) != 0;
      if (b->n_channels != channels || b->sample_rate_hz != rate) {
        if (b->n_channels < 1 || b->n_channels > msg::max_channels || !(b->sample_rate_hz > 0))
          throw Error(Exit::data, "block with {} channels at {} Hz on '{}' cannot be filtered", b->n_channels,
                      b->sample_rate_hz, p.str("in"));
        f.emplace(design(p, b->sample_rate_hz), b->n_channels);
        if (channels != 0) log::warn("stream changed to {} channels at {} Hz: filter redesigned", b->n_channels, b->sample_rate_hz);
        channels = b->n_channels;
        rate = b->sample_rate_hz;
      } else if (b->hdr.recording_id != recording || b->first_sample_index != next_sample ||
                 in.counters().seq.gaps() != gaps_seen) {
        f->reset();  // the samples do not continue the previous block: no state to carry
        ++resets;
      }
      recording = b->hdr.recording_id;
      next_sample = b->first_sample_index + b->n_samples;
      gaps_seen = in.counters().seq.gaps();

      auto o = out.loan();
      if (!o) continue;  // counted on the output port
      const std::uint32_t ns = std::min(b->n_samples, msg::max_block_samples);
      o->n_channels = channels;
      o->n_samples = ns;
      o->sample_rate_hz = rate;
      o->first_sample_index = b->first_sample_index;
      f->process(&b->data[0][0], msg::max_block_samples, &o->data[0][0], msg::max_block_samples, channels, ns);
      continue_trace(o->hdr, b->hdr, node.stage_id(), b.t_taken_ns());
      std::move(o).publish();
      if (last) {
        log::info("end of stream after {} blocks ({} filter resets)", in.counters().messages, resets);
        node.stop();
        break;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-filter", "Band-pass (and notch) filters SampleBlocks, state carried across blocks.",
                   specs(), run);
}
