// myoflow-relay: the pass-through stage. Takes each SampleBlock on `in`, writes it into a chunk
// loaned on `out`, appends its trace entry, publishes. It does nothing to the samples: it is
// the measuring stick for what one stage and one hop cost, and a template for real stages.
//
//   myoflow-relay in=raw out=relayed stage_id=2

#include <cstring>

#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("in", "raw", "input topic of SampleBlocks", "in", "SampleBlock");
  auto out = port_params("out", "relayed", "output topic of SampleBlocks", "out", "SampleBlock");
  s.insert(s.end(), out.begin(), out.end());
  s.push_back(runtime::wait_for_subscribers_param());
  return s;
}

void run(Node& node) {
  auto in = node.subscriber<msg::SampleBlock>("in");
  auto out = node.publisher<msg::SampleBlock>("out");
  node.wait_for_subscribers(out);
  node.ready();
  while (node.running()) {
    node.wait();
    while (auto block = in.take()) {
      auto loan = out.loan();
      if (!loan) continue;  // counted on the output port
      // Copy only the used samples of each channel row; the header is continued, not copied.
      const std::uint32_t nc = std::min(block->n_channels, msg::max_channels);
      const std::uint32_t ns = std::min(block->n_samples, msg::max_block_samples);
      loan->n_channels = nc;
      loan->n_samples = ns;
      loan->sample_rate_hz = block->sample_rate_hz;
      loan->first_sample_index = block->first_sample_index;
      for (std::uint32_t c = 0; c < nc; ++c) std::memcpy(loan->data[c], block->data[c], ns * sizeof(float));
      continue_trace(loan->hdr, block->hdr, node.stage_id(), block.t_taken_ns());
      const bool last = msg::is_end_of_stream(block->hdr);
      std::move(loan).publish();
      if (last) {
        log::info("end of stream after {} blocks", in.counters().messages);
        node.stop();
        break;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-relay", "Passes SampleBlocks through unchanged, adding its trace entry.",
                   specs(), run);
}
