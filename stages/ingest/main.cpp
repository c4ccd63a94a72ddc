// myoflow-ingest: a source of SampleBlocks on topic `out`, from any source URI (docs/ingest.md).
//
//   myoflow-ingest source=bundled: out=raw                          # the shipped 3DC participant
//   myoflow-ingest source='3dc:../shared/data/3dc-dataset?participant=2&split=test' pace=x10
//   myoflow-ingest source='synthetic:?channels=8&rate_hz=200&duration_s=30' pace=fast
//   myoflow-ingest source=rec:recordings/today pace=fast           # replays what myoflow-record wrote
//
// Blocks are `block_ms` of samples (cut short where the label changes or a recording ends) and
// carry the session and recording ids, the index of their first sample in the recording, and the
// ground-truth label. Pacing: `realtime` releases each block when its last sample would have
// been acquired, recordings back to back; `fast` as fast as the transport takes them; `x4` (any
// factor) 4 times real time. The last block carries FLAG_END_OF_STREAM so the graph drains.
// `duration_s` ends the stream early: the block that reaches that many seconds of signal is the last.

#include <charconv>
#include <cmath>

#include "myoflow/ingest/blocks.hpp"
#include "myoflow/ingest/source.hpp"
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
      {"source", "synthetic:", "source URI: 3dc:, longterm3dc:, kanoga:, csv:, npy:, bundled:, synthetic:, rec: (docs/ingest.md)"},
      ParamSpec::real("block_ms", 10, Range::above(0), "milliseconds of samples per block (at most 64 samples)"),
      {"pace", "realtime", "realtime, fast, or x<factor>"},
      ParamSpec::integer("stream_id", 1, Range::closed(0, 4294967295.0), "id of this stream in every header"),
      ParamSpec::real("wait_for_subscribers_s", 10, Range::at_least(0),
                      "wait this long for a subscriber before the first block (and before the end of stream, if "
                      "none is connected)"),
      ParamSpec::choice("session_ids", "keep",
                        {{"keep", "each block names its recording's session"},
                         {"none", "every block says session 0, as an armband that does not know it was put back on "
                                  "(adapt then detects the change)"}},
                        "the session id of the blocks"),
      ParamSpec::real("duration_s", 0, Range::at_least(0),
                      "end the stream after this many seconds of signal (whole blocks); 0 = the whole source"),
  };
  auto out = port_params("out", "raw", "output topic of SampleBlocks", "out", "SampleBlock");
  s.insert(s.end(), out.begin(), out.end());
  return s;
}

void run(Node& node) {
  const Params& p = node.params();
  auto source = ingest::open_source(p.str("source"));
  const bool keep_sessions = p.str("session_ids") == "keep";
  const auto& info = source->info();
  const double block_samples_d = p.real("block_ms") * info.sample_rate_hz / 1000.0;
  const auto block_samples = static_cast<std::uint32_t>(std::lround(block_samples_d));
  if (block_samples < 1 || block_samples > msg::max_block_samples || std::abs(block_samples_d - block_samples) > 1e-9)
    throw Error(Exit::usage, "block_ms={} is {} samples at {} Hz: it must be a whole number of 1..{} samples",
                p.real("block_ms"), block_samples_d, info.sample_rate_hz, msg::max_block_samples);
  if (info.n_channels > msg::max_channels)
    throw Error(Exit::data, "{} has {} channels; a SampleBlock holds {}", info.description, info.n_channels, msg::max_channels);
  if (info.block_samples != 0 && info.block_samples != block_samples)
    log::warn("{} was cut into blocks of {} samples; block_ms={} cuts {}: the replayed blocks will differ from the "
              "recorded ones (the samples will not)", info.description, info.block_samples, p.real("block_ms"), block_samples);
  const double pace = parse_pace(p.str("pace"));
  const auto stream = static_cast<std::uint32_t>(p.integer("stream_id"));
  const double duration_s = p.real("duration_s");
  log::info("source: {}", info.description);

  auto out = node.publisher<msg::SampleBlock>("out");
  node.ready();
  if (!node.await_subscribers(out, p.real("wait_for_subscribers_s")))
    log::warn("no subscriber on '{}' after {} s: starting anyway", p.str("out"), p.real("wait_for_subscribers_s"));

  const std::int64_t t0 = now_ns();
  double signal_s = 0;  // seconds of signal released so far
  std::optional<ingest::Recording> rec = source->next();
  std::uint64_t recordings = 0;
  bool cut = false;      // duration_s reached: the last block is out
  double released_s = 0;  // seconds of signal up to the end of the last block released
  while (rec && node.running() && !cut) {
    std::optional<ingest::Recording> next = source->next();  // read ahead: the last block must know it is last
    const double rate = rec->sample_rate_hz;
    std::size_t total = rec->n_samples();
    ingest::for_each_block(*rec, block_samples, [&](std::size_t first, std::uint32_t n, std::int32_t label) {
      if (!node.running() || cut) return;
      const double start_s = signal_s + static_cast<double>(first) / rate;
      const double end_s = signal_s + static_cast<double>(first + n) / rate;
      std::int64_t source_time = now_ns();
      if (pace > 0) {
        const std::int64_t t_ready = t0 + static_cast<std::int64_t>(pace * end_s * 1e9);
        while (node.running() && now_ns() < t_ready) node.wait(t_ready - now_ns());
        source_time = t0 + static_cast<std::int64_t>(pace * start_s * 1e9);
      } else {
        node.wait(0);  // keeps StageStats flowing at full speed
      }
      cut = duration_s > 0 && end_s >= duration_s;
      const auto fill = [&](msg::SampleBlock& b) {
        start_trace(b.hdr, stream, source_time, label, node.stage_id(), now_ns());
        b.hdr.session_id = keep_sessions ? rec->session_id : 0;
        b.hdr.recording_id = rec->recording_id;
        b.n_channels = rec->n_channels;
        b.n_samples = n;
        b.sample_rate_hz = rate;
        b.first_sample_index = rec->first_sample + first;
        ingest::copy_block(*rec, first, n, &b.data[0][0], msg::max_block_samples);
      };
      if ((!next && first + n == total) || cut) {
        node.end_stream(out, fill);  // the last block carries the end of stream, even through a full pool
      } else if (auto b = out.loan()) {
        fill(*b);
        std::move(b).publish();
      } else {
        return;  // pool exhausted: counted as dropped on the port
      }
      released_s = end_s;
    });
    signal_s += static_cast<double>(total) / rate;
    ++recordings;
    rec = std::move(next);
  }
  log::info("published {} blocks of {} recordings ({:.1f} s of signal, {} dropped)", out.counters().messages,
            recordings, released_s, out.counters().dropped);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-ingest", "Publishes blocks of EMG samples from a source.", specs(), run);
}
