// myoflow-sink: the end of a measuring graph. Takes messages of `type` on `in` and reports, from the
// traces they carry, the rate and every stage's and hop's latency: one line per `report_s`, and
// a table at the end of the stream (FLAG_END_OF_STREAM), on `count` messages, or on SIGTERM.
// Stage names come from the StageStats on `stats`. A Prediction stream is also scored against
// the ground-truth labels it carries: in total, per model version and, when it carries several
// sessions (Header.session_id, e.g. one per day), per session with the versions that served it.
//
//   myoflow-sink in=relayed stage_id=3
//   myoflow-sink in=features type=FeatureFrame

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <type_traits>

#include <fmt/ranges.h>

#include "myoflow/sink/stage_params.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/text.hpp"
#include "myoflow/sink/accuracy_report.hpp"
#include "myoflow/sink/dumps.hpp"
#include "myoflow/sink/latency_report.hpp"
#include "myoflow/sink/trace_recorder.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

// Whether a message carries data, or is only an end-of-stream marker.
template <class T> bool has_payload(const T& m) {
  if constexpr (std::is_same_v<T, msg::SampleBlock>) return m.n_samples > 0;
  if constexpr (std::is_same_v<T, msg::FeatureFrame>) return m.n_values > 0;
  if constexpr (std::is_same_v<T, msg::Prediction>) return m.n_classes > 0;
  if constexpr (std::is_same_v<T, msg::LabelSpan>) return !msg::is_end_of_stream(m.hdr);
  return true;
}

// Samples a message stands for (SampleBlock), else 0.
template <class T> std::uint64_t samples_of(const T& m) {
  if constexpr (std::is_same_v<T, msg::SampleBlock>) return m.n_samples;
  return 0;
}

template <msg::Topic T> void run_typed(Node& node) {
  const Params& p = node.params();
  auto in = node.subscriber<T>("in");
  std::optional<Subscriber<msg::StageStats>> stats;
  if (!p.str("stats").empty()) {
    PortConfig c;
    c.topic = p.str("stats");
    c.backend = node.transport().has_iox() ? Backend::iox : Backend::dds;
    c.depth = 64;
    c.history = 1;  // each node's latest, so stages that started first are named too
    stats.emplace(node.transport().subscriber<msg::StageStats>(c));
  }
  const auto count = static_cast<std::uint64_t>(p.integer("count"));
  const auto report_ns = static_cast<std::int64_t>(p.real("report_s") * 1e9);
  sink::LatencyReport report;
  std::optional<sink::TraceRecorder> recorder;  // records=: every trace, for myoflow bench latency
  if (!p.str("records").empty()) recorder.emplace(p.str("records"));
  using Dump = std::conditional_t<std::is_same_v<T, msg::Prediction>, sink::PredictionDump, sink::FrameDump>;
  std::optional<Dump> dump;
  if (!p.str("dump").empty()) {
    if constexpr (std::is_same_v<T, msg::FeatureFrame>) dump.emplace(p.str("dump"), runtime::split_list(p.str("sets")));
    else if constexpr (std::is_same_v<T, msg::Prediction>) dump.emplace(p.str("dump"));
    else throw Error(Exit::usage, "dump= is for type=FeatureFrame or type=Prediction");
  }
  node.ready();

  std::int64_t first_ns = 0, last_ns = 0, next_report = now_ns() + report_ns;
  std::uint64_t samples = 0, first_samples = 0, window_messages = 0;
  sink::AccuracyReport accuracy;  // Prediction: against the ground-truth label, per version and session
  bool end = false;
  while (node.running() && !end) {
    node.wait();
    while (stats) {
      auto s = stats->take();
      if (!s) break;
      report.name_stage(static_cast<std::uint16_t>(s->stage_id), std::string(s->node, strnlen(s->node, sizeof s->node)));
      if (recorder) recorder->note(*s);
    }
    while (auto block = in.take()) {
      report.record(block->hdr, block.t_taken_ns());
      if (recorder) recorder->record(block->hdr, block.t_taken_ns(), has_payload(*block));
      last_ns = block.t_taken_ns();
      if (first_ns == 0) {
        first_ns = last_ns;
        first_samples = samples_of(*block);  // rates count what arrived after the first arrival
      }
      samples += samples_of(*block);
      if constexpr (std::is_same_v<T, msg::Prediction>)
        if (block->n_classes > 0)
          accuracy.record(block->hdr.session_id, block->model_version, block->hdr.label, block->gesture);
      if constexpr (std::is_same_v<T, msg::FeatureFrame> || std::is_same_v<T, msg::Prediction>)
        if (dump) dump->add(*block);
      ++window_messages;
      if (msg::is_end_of_stream(block->hdr) || (count > 0 && report.messages() >= count)) {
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
  const std::string sample_rate =
      samples == 0 ? std::string()
                   : fmt::format(" ({} samples, {:.0f} samples/s)", samples,
                                 span_s > 0 ? static_cast<double>(samples - first_samples) / span_s : 0.0);
  fmt::print("{}: {} messages in {:.2f} s: {:.1f} msg/s{}; {} gaps, {} out of order, {} refused{}\n{}", node.name(),
             report.messages(), span_s, rate, sample_rate, in.counters().seq.gaps(),
             in.counters().seq.out_of_order(), in.counters().dropped, end ? "" : " (stopped before end of stream)",
             report.table(node.name()));
  fmt::print("{}", accuracy.lines());
  std::fflush(stdout);
  if (recorder) {
    // The stages upstream stop once the end of stream has passed them, and their last StageStats
    // say so: wait a little for those, so stages.csv holds their final counts.
    const std::int64_t until = now_ns() + 3'000'000'000;
    while (stats && end && node.running() && !recorder->all_stopped(node.stage_id()) && now_ns() < until) {
      node.wait(20'000'000);
      while (auto s = stats->take()) recorder->note(*s);
    }
    recorder->finish({node.stage_id(), node.name(), p.str("in"), in.counters().messages, in.counters().dropped,
                      in.counters().seq.gaps(), in.counters().seq.out_of_order(), node.uptime_ns(),
                      runtime::process_cpu_ns()});
  }
  if constexpr (std::is_same_v<T, msg::FeatureFrame> || std::is_same_v<T, msg::Prediction>)
    if (dump) dump->write();
}

void run(Node& node) {
  const std::string& type = node.params().str("type");
  if (type == "SampleBlock") return run_typed<msg::SampleBlock>(node);
  if (type == "FeatureFrame") return run_typed<msg::FeatureFrame>(node);
  if (type == "Prediction") return run_typed<msg::Prediction>(node);
  if (type == "LabelSpan") return run_typed<msg::LabelSpan>(node);
  throw Error(Exit::software, "type={} passed its parameter check but has no reader here", type);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-sink", "Reports rate and per-stage, per-hop latency from the data's traces.",
                   sink::stage_params(), run);
}
