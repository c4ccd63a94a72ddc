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

#include "myoflow/features/feature_set.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/sink/accuracy_report.hpp"
#include "myoflow/sink/latency_report.hpp"
#include "myoflow/sink/trace_recorder.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("in", "relayed", "input topic", "in", "$type");
  s.push_back({"type", "SampleBlock", "type of the input: SampleBlock, FeatureFrame, Prediction, LabelSpan"});
  s.push_back({"count", "0", "stop after this many messages; 0 = at end of stream or when stopped"});
  s.push_back({"report_s", "1", "seconds between rate lines on stderr; 0 = none"});
  s.push_back({"dump", "",
                "at the end write what arrived: FeatureFrame to <dump>/<set>.npy, labels.npy, windows.npy; Prediction to "
                "<dump>/predictions.npy (per window: session, window index, model version, label, decision)"});
  s.push_back({"sets", "", "FeatureFrame with dump: names of the feature sets to expect, comma-separated"});
  s.push_back({"records", "", "write every message's trace to <records>/records.csv and each stage's counters to "
                              "<records>/stages.csv (myoflow bench latency)"});
  return s;
}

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

// What a FeatureFrame sink keeps when asked to dump: the same files as `myoflow extract`.
class FrameDump {
 public:
  FrameDump(std::string dir, const std::string& sets) : dir_(std::move(dir)) {
    std::size_t start = 0;
    while (start < sets.size()) {
      const auto end = std::min(sets.find(',', start), sets.size());
      if (end > start) names_.push_back(sets.substr(start, end - start));
      start = end + 1;
    }
    if (names_.empty()) throw Error(Exit::usage, "dump= needs sets= naming the feature sets to expect");
    values_.resize(names_.size());
    shapes_.resize(names_.size());
  }
  void add(const msg::FeatureFrame& f) {
    if (f.n_values == 0) return;  // the end-of-stream marker
    for (std::size_t i = 0; i < names_.size(); ++i) {
      if (f.feature_set != features::feature_set_id(names_[i])) continue;
      // Every frame of a set must have the first one's shape (a stream that changed channel count
      // mid-way does not): one .npy holds one shape. Others are left out, counted and logged.
      const std::vector<std::size_t> shape(f.dims, f.dims + std::min(f.n_dims, 3u));
      std::size_t size = 1;
      for (auto d : shape) size *= d;
      if (size != f.n_values || f.n_values > msg::max_feature_values ||
          (!values_[i].empty() && shape != shapes_[i])) {
        if (misshapen_++ == 0)
          log::error("window {} of set {}: {} values of shape ({}), the dump holds shape ({}); such frames are left "
                     "out of the dump and counted", f.window_index, names_[i], f.n_values, fmt::join(shape, ", "),
                     fmt::join(shapes_[i], ", "));
        return;
      }
      shapes_[i] = shape;
      values_[i].insert(values_[i].end(), f.values, f.values + f.n_values);
      if (i == 0) {
        labels_.push_back(f.hdr.label);
        windows_.insert(windows_.end(), {static_cast<std::int32_t>(f.hdr.session_id), static_cast<std::int32_t>(f.hdr.recording_id),
                                         static_cast<std::int32_t>(f.recording_window), static_cast<std::int32_t>(f.first_sample)});
      }
      return;
    }
    ++unknown_;
  }
  void write() const {
    std::filesystem::create_directories(dir_);
    for (std::size_t i = 0; i < names_.size(); ++i) {
      // Rows of this set as kept: a set whose frames were lost or left out has fewer than labels.npy.
      std::size_t per_row = 1;
      for (auto d : shapes_[i]) per_row *= d;
      std::vector<std::size_t> dims = {per_row == 0 ? 0 : values_[i].size() / per_row};
      if (dims[0] != labels_.size())
        log::warn("{}: {} windows of set {}, {} in labels.npy: frames of this set were lost or left out", dir_, dims[0],
                  names_[i], labels_.size());
      dims.insert(dims.end(), shapes_[i].begin(), shapes_[i].end());
      runtime::write_npy(dir_ + "/" + names_[i] + ".npy", dims, values_[i].data());
    }
    runtime::write_npy(dir_ + "/labels.npy", {labels_.size()}, labels_.data());
    runtime::write_npy(dir_ + "/windows.npy", {labels_.size(), 4}, windows_.data());
    log::info("dumped {} windows to {} ({} frames of other sets ignored, {} of another shape left out)", labels_.size(),
              dir_, unknown_, misshapen_);
  }

 private:
  std::string dir_;
  std::vector<std::string> names_;
  std::vector<std::vector<float>> values_;
  std::vector<std::vector<std::size_t>> shapes_;
  std::vector<std::int32_t> labels_, windows_;
  std::uint64_t unknown_ = 0, misshapen_ = 0;
};

// What a Prediction sink keeps when asked to dump: one int32 row per window, so that two sinks of
// the same windows (a served and a static model) can be compared window by window afterwards.
class PredictionDump {
 public:
  explicit PredictionDump(std::string dir) : dir_(std::move(dir)) {}
  void add(const msg::Prediction& p) {
    if (p.n_classes == 0) return;  // the end-of-stream marker
    rows_.insert(rows_.end(), {static_cast<std::int32_t>(p.hdr.session_id), static_cast<std::int32_t>(p.window_index),
                               static_cast<std::int32_t>(p.model_version), p.hdr.label, p.gesture});
  }
  void write() const {
    std::filesystem::create_directories(dir_);
    runtime::write_npy(dir_ + "/predictions.npy", {rows_.size() / 5, 5}, rows_.data());
    log::info("dumped {} predictions to {}/predictions.npy", rows_.size() / 5, dir_);
  }

 private:
  std::string dir_;
  std::vector<std::int32_t> rows_;
};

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
  using Dump = std::conditional_t<std::is_same_v<T, msg::Prediction>, PredictionDump, FrameDump>;
  std::optional<Dump> dump;
  if (!p.str("dump").empty()) {
    if constexpr (std::is_same_v<T, msg::FeatureFrame>) dump.emplace(p.str("dump"), p.str("sets"));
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
                      in.counters().seq.gaps(), in.counters().seq.out_of_order()});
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
  throw Error(Exit::usage, "type={} is not one of SampleBlock, FeatureFrame, Prediction, LabelSpan", type);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-sink", "Reports rate and per-stage, per-hop latency from the data's traces.",
                   specs(), run);
}
