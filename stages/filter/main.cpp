// myoflow-filter: the causal band-pass (and optional notch) of DESIGN section 1, streaming mode.
// One StreamingFilter over the continuous signal of each recording: the state is carried
// across blocks and reset where the samples are not continuous (a new recording, a seq gap).
//
//   myoflow-filter in=raw out=filtered low_hz=20 high_hz=495 order=4 notch_hz=50

#include <algorithm>
#include <cstring>
#include <optional>

#include "myoflow/filter/block_filter.hpp"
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
                        ParamSpec::real("low_hz", 20, Range::above(0), "band-pass lower edge"),
                        ParamSpec::real("high_hz", 495, Range::above(0), "band-pass upper edge (below half the sample rate)"),
                        ParamSpec::integer("order", 4, Range::closed(1, filter::max_butterworth_order),
                                           "Butterworth design order (the band-pass has twice this order)"),
                        ParamSpec::real("notch_hz", 0, Range::at_least(0), "notch frequency (50 or 60 for mains); 0 = no notch"),
                        ParamSpec::real("notch_q", 30, Range::above(0), "quality factor of the notch"),
                        runtime::wait_for_subscribers_param(),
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
  // The edges can only be checked against a sample rate, which comes with the first block (a
  // rate they do not fit refuses that format's blocks, see BlockFilter).
  auto in = node.subscriber<msg::SampleBlock>("in");
  auto out = node.publisher<msg::SampleBlock>("out");
  node.wait_for_subscribers(out);
  node.ready();

  filter::BlockFilter bf([&p](double rate_hz) { return design(p, rate_hz); });
  bool logged[5] = {};  // the first refusal of each kind is logged, all are counted
  // The end of stream goes downstream whatever became of the last block: with it, or in an empty
  // block of its own if it was refused or found no chunk (Node::end_stream).
  auto end_in_empty_block = [&](const msg::SampleBlock& b, std::int64_t t_taken_ns) {
    node.end_stream(out, [&](msg::SampleBlock& o) {
      o.n_channels = std::max<std::uint32_t>(1, bf.channels());
      o.n_samples = 0;
      o.sample_rate_hz = bf.sample_rate_hz() > 0 ? bf.sample_rate_hz() : 1.0;
      o.first_sample_index = 0;
      continue_trace(o.hdr, b.hdr, node.stage_id(), t_taken_ns);
    });
  };
  while (node.running()) {
    node.wait();
    while (auto b = in.take()) {
      const bool last = msg::is_end_of_stream(b->hdr);
      auto o = out.loan();
      if (!o) {
        if (!last) continue;  // counted on the output port
        end_in_empty_block(*b, b.t_taken_ns());
      } else if (const auto r = bf.process(*b, in.counters().seq.gaps(), *o);
                 r.outcome == filter::BlockFilter::Outcome::refused) {
        in.refuse();
        auto& seen = logged[static_cast<int>(r.fault)];
        if (!seen) log::error("{}; refused (counted as refused input; later {} refusals are counted, not logged)",
                              r.reason, filter::nick(r.fault));
        seen = true;
        o = {};  // nothing of a refused block goes out
        if (last) end_in_empty_block(*b, b.t_taken_ns());
      } else {
        if (r.redesigned)
          log::warn("stream changed to {} channels at {} Hz: filter redesigned ({} format changes)", bf.channels(),
                    bf.sample_rate_hz(), bf.redesigns());
        continue_trace(o->hdr, b->hdr, node.stage_id(), b.t_taken_ns());
        std::move(o).publish();  // the last block carries the end-of-stream flag on (continue_trace)
      }
      if (last) {
        log::info("end of stream after {} blocks ({} filter resets, {} format changes, {} blocks refused)",
                  in.counters().messages, bf.resets(), bf.redesigns(), bf.refused());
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
