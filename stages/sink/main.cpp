// myoflow-sink: the end of a measuring graph. Takes SampleBlocks on `in` and reports, from the
// traces they carry, the rate and every stage's and hop's latency: one line per `report_s`, and
// a table at the end of the stream (FLAG_END_OF_STREAM), on `count` messages, or on SIGTERM.
// Stage names come from the StageStats on `stats`.
//
//   myoflow-sink in=relayed stage_id=3

#include <unistd.h>

#include <cstring>
#include <optional>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/sink/latency_report.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("in", "relayed", "input topic of SampleBlocks");
  s.push_back({"count", "0", "stop after this many messages; 0 = at end of stream or when stopped"});
  s.push_back({"report_s", "1", "seconds between rate lines on stderr; 0 = none"});
  return s;
}

void run(Node& node) {
  const Params& p = node.params();
  auto in = node.subscriber<msg::SampleBlock>("in");
  std::optional<Subscriber<msg::StageStats>> stats;
  if (!p.str("stats").empty()) {
    PortConfig c;
    c.topic = p.str("stats");
    c.backend = node.transport().has_iox() ? Backend::iox : Backend::dds;
    c.depth = 64;
    stats.emplace(node.transport().subscriber<msg::StageStats>(c));
  }
  const auto count = static_cast<std::uint64_t>(p.integer("count"));
  const auto report_ns = static_cast<std::int64_t>(p.real("report_s") * 1e9);
  sink::LatencyReport report;
  node.ready();

  std::int64_t first_ns = 0, last_ns = 0, next_report = now_ns() + report_ns;
  std::uint64_t samples = 0, first_samples = 0, window_messages = 0;
  bool end = false;
  while (node.running() && !end) {
    node.wait();
    while (stats) {
      auto s = stats->take();
      if (!s) break;
      report.name_stage(static_cast<std::uint16_t>(s->stage_id), std::string(s->node, strnlen(s->node, sizeof s->node)));
    }
    while (auto block = in.take()) {
      report.record(block->hdr, block.t_taken_ns());
      last_ns = block.t_taken_ns();
      if (first_ns == 0) {
        first_ns = last_ns;
        first_samples = block->n_samples;  // rates count what arrived after the first arrival
      }
      samples += block->n_samples;
      ++window_messages;
      if ((block->hdr.flags & msg::flag_end_of_stream) != 0 || (count > 0 && report.messages() >= count)) {
        end = true;
        break;
      }
    }
    if (report_ns > 0 && now_ns() >= next_report) {
      log::info("{} msg/s, end to end p50 {:.1f} µs p99 {:.1f} µs, {} gaps", window_messages,
                static_cast<double>(report.end_to_end().quantile(0.5)) / 1e3,
                static_cast<double>(report.end_to_end().quantile(0.99)) / 1e3, in.counters().seq.gaps());
      window_messages = 0;
      next_report += report_ns;
    }
  }
  const double span_s = static_cast<double>(last_ns - first_ns) / 1e9;
  const double rate = span_s > 0 ? static_cast<double>(report.messages() - 1) / span_s : 0.0;
  fmt::print("{}: {} messages ({} samples) in {:.2f} s: {:.1f} msg/s, {:.0f} samples/s; {} gaps, {} out of order, "
             "{} refused{}\n{}",
             node.name(), report.messages(), samples, span_s, rate,
             span_s > 0 ? static_cast<double>(samples - first_samples) / span_s : 0.0, in.counters().seq.gaps(),
             in.counters().seq.out_of_order(), in.counters().dropped, end ? "" : " (stopped before end of stream)",
             report.table(node.name()));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-sink", "Reports rate and per-stage, per-hop latency from the data's traces.",
                   specs(), run);
}
