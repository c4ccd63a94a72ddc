// myoflow-gain: an out-of-tree stage, written against the installed myoflow::runtime. It scales
// every sample of each SampleBlock by `gain` and passes the block on with its trace entry, so
// the hop it adds is measured like any built-in stage's. Beside `myoflow` (same bin folder) it is
// a stage a graph can name:
//
//   - id: gain
//     stage: gain
//     params: { in: raw, out: scaled, gain: 0.5 }

#include <algorithm>

#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("in", "raw", "input topic of SampleBlocks", "in", "SampleBlock");
  auto out = port_params("out", "scaled", "output topic of the scaled SampleBlocks", "out", "SampleBlock");
  s.insert(s.end(), out.begin(), out.end());
  s.push_back(ParamSpec::real("gain", 1, Range::closed(-1e6, 1e6), "factor on every sample"));
  s.push_back(runtime::wait_for_subscribers_param());
  return s;
}

void run(Node& node) {
  const auto gain = static_cast<float>(node.params().real("gain"));
  auto in = node.subscriber<msg::SampleBlock>("in");
  auto out = node.publisher<msg::SampleBlock>("out");
  node.wait_for_subscribers(out);
  node.ready();
  while (node.running()) {
    node.wait();
    while (auto block = in.take()) {
      const std::uint32_t nc = std::min(block->n_channels, msg::max_channels);
      const std::uint32_t ns = std::min(block->n_samples, msg::max_block_samples);
      auto fill = [&](msg::SampleBlock& o) {
        o.n_channels = nc;
        o.n_samples = ns;
        o.sample_rate_hz = block->sample_rate_hz;
        o.first_sample_index = block->first_sample_index;
        for (std::uint32_t c = 0; c < nc; ++c)
          for (std::uint32_t i = 0; i < ns; ++i) o.data[c][i] = gain * block->data[c][i];
        continue_trace(o.hdr, block->hdr, node.stage_id(), block.t_taken_ns());
      };
      if (msg::is_end_of_stream(block->hdr)) {
        node.end_stream(out, fill);  // forwards the marker, then stops the loop
        break;
      }
      auto loan = out.loan();
      if (!loan) continue;  // counted on the output port
      fill(*loan);
      std::move(loan).publish();
    }
  }
  log::info("{} blocks scaled by {}", in.counters().messages, gain);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-gain", "Scales SampleBlocks by a constant gain.", specs(), run);
}
