// myoflow-ingest: a source of SampleBlocks on topic `out`.
//
//   myoflow-ingest source=synthetic channels=10 rate_hz=1000 block=50 duration_s=10 out=raw
//
// Pacing: `realtime` releases each block when its last sample would have been acquired;
// `fast` publishes as fast as the pools allow; `x4` (any factor) runs 4 times real time.
// The last block carries FLAG_END_OF_STREAM so the graph drains and stops.

#include <charconv>

#include "myoflow/ingest/synthetic.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

// Seconds of wall time per second of signal: 1 for realtime, 0 for fast, 1/N for xN.
double parse_pace(const std::string& p) {
  if (p == "realtime") return 1.0;
  if (p == "fast") return 0.0;
  double factor = 0;
  if (p.size() > 1 && p[0] == 'x') {
    auto [end, ec] = std::from_chars(p.data() + 1, p.data() + p.size(), factor);
    if (ec == std::errc{} && end == p.data() + p.size() && factor > 0) return 1.0 / factor;
  }
  throw Error(Exit::usage, "pace={} is not one of realtime, fast, x<factor> (e.g. x4)", p);
}

std::vector<ParamSpec> specs() {
  std::vector<ParamSpec> s = {
      {"source", "synthetic", "where samples come from: synthetic"},
      {"channels", "10", "channels of the synthetic source, 1..16"},
      {"rate_hz", "1000", "sample rate of the synthetic source"},
      {"gestures", "11", "gestures the synthetic source cycles through"},
      {"gesture_s", "5", "seconds each synthetic gesture is held"},
      {"seed", "1", "seed of the synthetic source"},
      {"block", "50", "samples per block, 1..64"},
      {"duration_s", "10", "seconds of signal, then end of stream; 0 = until stopped"},
      {"pace", "realtime", "realtime, fast, or x<factor>"},
      {"stream_id", "1", "id of this stream in every header"},
      {"wait_for_subscribers_s", "10", "wait this long for a subscriber before the first block"},
  };
  auto out = port_params("out", "raw", "output topic of SampleBlocks");
  s.insert(s.end(), out.begin(), out.end());
  return s;
}

void run(Node& node) {
  const Params& p = node.params();
  if (p.str("source") != "synthetic")
    throw Error(Exit::usage, "source={} is not known; available: synthetic", p.str("source"));
  ingest::SyntheticConfig cfg;
  cfg.n_channels = static_cast<std::uint32_t>(p.integer("channels"));
  cfg.sample_rate_hz = p.real("rate_hz");
  cfg.n_gestures = static_cast<std::uint32_t>(p.integer("gestures"));
  cfg.gesture_s = p.real("gesture_s");
  cfg.seed = static_cast<std::uint64_t>(p.integer("seed"));
  ingest::Synthetic source(cfg);
  const auto block = p.integer("block");
  if (block < 1 || block > msg::max_block_samples)
    throw Error(Exit::usage, "block={} is outside 1..{}", block, msg::max_block_samples);
  const double pace = parse_pace(p.str("pace"));
  const double duration_s = p.real("duration_s");
  const auto total_blocks = static_cast<std::uint64_t>(duration_s * cfg.sample_rate_hz / static_cast<double>(block));
  const auto stream = static_cast<std::uint32_t>(p.integer("stream_id"));

  auto out = node.publisher<msg::SampleBlock>("out");
  node.ready();
  if (!node.await_subscribers(out, p.real("wait_for_subscribers_s")))
    log::warn("no subscriber on '{}' after {} s: starting anyway", p.str("out"), p.real("wait_for_subscribers_s"));

  const std::int64_t t0 = now_ns();
  const double block_s = static_cast<double>(block) / cfg.sample_rate_hz;
  for (std::uint64_t i = 0; node.running() && (duration_s <= 0 || i < total_blocks); ++i) {
    // A block exists once its last sample is acquired; its source time is its first sample's.
    const std::int64_t t_ready = t0 + static_cast<std::int64_t>(pace * block_s * 1e9 * static_cast<double>(i + 1));
    if (pace > 0) {
      while (node.running() && now_ns() < t_ready) node.wait(t_ready - now_ns());
      if (!node.running()) break;
    } else {
      node.wait(0);  // keeps StageStats flowing at full speed
    }
    auto loan = out.loan();
    if (!loan) continue;  // pool exhausted: counted as dropped on the port
    const std::int64_t t_in = now_ns();
    const std::int32_t label = source.fill(*loan, static_cast<std::uint32_t>(block));
    const auto source_time = pace > 0 ? t_ready - static_cast<std::int64_t>(pace * block_s * 1e9) : t_in;
    start_trace(loan->hdr, stream, source_time, label, node.stage_id(), t_in);
    if (duration_s > 0 && i + 1 == total_blocks) loan->hdr.flags |= msg::flag_end_of_stream;
    std::move(loan).publish();
  }
  log::info("published {} blocks ({} dropped)", out.counters().messages, out.counters().dropped);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-ingest", "Publishes blocks of EMG samples from a source.", specs(), run);
}
