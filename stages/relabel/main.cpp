// myoflow-relabel: the online pseudo-labeller. Runs the SCADANN stability heuristic (or MV) on the
// live Prediction stream and publishes LabelSpans as soon as each is decided: a stable run
// extending (kept), an instability resolved and kept (kept), a look-back relabelling of earlier
// windows (relabeled), an instability too long to keep or an unfinished tail (dropped).
//
//   myoflow-relabel in=predictions out=labels method=heuristic threshold=0.65 look_back=true
//   myoflow-relabel ... dump=/tmp/relabel   # probs.npy, offsets.npy, online.npy for myoflow relabel
//
// One sequence per session (header session_id), or per recording with scope=recording; a new
// session (or recording) finishes the sequence before (tail rule) and starts the next. The end of
// stream finishes the last one and is forwarded (a LabelSpan with FLAG_END_OF_STREAM, no windows).
// Over a whole session the spans, applied in order, equal `myoflow relabel` offline on the same
// predictions (tested). Decision delay (windows between a window's arrival and its first label)
// is logged per sequence and at the end.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <variant>

#include "myoflow/relabel/stability.hpp"
#include "myoflow/relabel/stability_stream.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/latency_histogram.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/quantile.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("in", "predictions", "input topic of Predictions", "in", "Prediction");
  auto out = port_params("out", "labels", "output topic of LabelSpans", "out", "LabelSpan");
  s.insert(s.end(), out.begin(), out.end());
  s.insert(s.end(), {
                        {"method", "heuristic", "heuristic (SCADANN stability) or mv (multiple votes)"},
                        {"threshold", "0.65", "heuristic: stability threshold theta in (0, 1); 0.85 for 7 classes"},
                        {"window_s", "1.5", "heuristic: stability window W (and the initial window)"},
                        {"max_unstable_s", "2", "heuristic: longest instability that is kept"},
                        {"look_back", "true", "heuristic: relabel back to the entropy jump on kept transitions"},
                        {"look_back_s", "0.5", "heuristic: look-back length"},
                        {"mv_half_window_s", "1", "mv: window before (and after) each window"},
                        {"hop_s", "0.05", "hop between windows (the features' hop)"},
                        {"scope", "session", "session: one sequence per session_id; recording: one per recording_id"},
                        {"dump", "", "at the end write <dump>/probs.npy, offsets.npy, online.npy (labels), windows.npy, versions.npy (model)"},
                        {"wait_for_subscribers_s", "0", "before reporting ready, wait this long for a subscriber on out"},
                    });
  return s;
}

using Stream = std::variant<relabel::StabilityStream, relabel::MvStream>;

double quantile(std::vector<std::size_t> v, double q) { return static_cast<double>(runtime::nearest_rank_unsorted(v, q)); }

// What the stage keeps to answer `dump=`: every row and the applied labels, all sequences.
struct Dump {
  std::vector<float> probs;
  std::vector<std::int32_t> offsets{0}, online, windows, versions;
  std::size_t classes = 0;
  void write(const std::string& dir) const {
    std::filesystem::create_directories(dir);
    const std::size_t n = online.size();
    write_npy(dir + "/probs.npy", {n, classes}, probs.data());
    write_npy(dir + "/offsets.npy", {offsets.size()}, offsets.data());
    write_npy(dir + "/online.npy", {n}, online.data());
    write_npy(dir + "/windows.npy", {n}, windows.data());
    write_npy(dir + "/versions.npy", {n}, versions.data());
    log::info("dumped {} windows in {} sequences to {}", n, offsets.size() - 1, dir);
  }
};

void run(Node& node) {
  const Params& p = node.params();
  const std::string method = p.str("method"), scope = p.str("scope");
  if (method != "heuristic" && method != "mv")
    throw Error(Exit::usage, "method={} is not one of heuristic, mv", method);
  if (scope != "session" && scope != "recording")
    throw Error(Exit::usage, "scope={} is not one of session, recording", scope);
  const double hop_s = p.real("hop_s");
  const auto cfg = relabel::stability_config_from_seconds(p.real("window_s"), p.real("max_unstable_s"),
                                                          p.real("look_back_s"), hop_s, p.real("threshold"),
                                                          p.flag("look_back"));
  const double mv_h = std::round(p.real("mv_half_window_s") / hop_s);
  if (!(mv_h >= 1 && mv_h < 1e9)) throw Error(Exit::usage, "mv_half_window_s is under one hop of {} s", hop_s);
  const auto mv_half = static_cast<std::size_t>(mv_h);
  const bool by_recording = scope == "recording";

  auto in = node.subscriber<msg::Prediction>("in");
  auto out = node.publisher<msg::LabelSpan>("out");
  if (const double w = p.real("wait_for_subscribers_s"); w > 0 && !node.await_subscribers(out, w))
    log::warn("no subscriber on '{}' after {} s", p.str("out"), w);
  if (method == "heuristic")
    log::info("stability heuristic: W {} windows, theta {}, L {}, look-back {}, per {}", cfg.window, cfg.threshold,
              cfg.max_unstable, cfg.look_back ? fmt::format("{}", cfg.look_back_segments) : std::string("off"), scope);
  else
    log::info("multiple votes: half-window {} windows, per {}", mv_half, scope);
  node.ready();

  std::optional<Stream> stream;
  std::size_t classes = 0;
  std::uint32_t session = 0, recording = 0;
  std::vector<std::uint64_t> windows, versions;  // per row of the current sequence
  std::vector<relabel::Decision> decisions;
  std::vector<std::int32_t> labels;              // the current sequence's applied labels
  std::vector<std::size_t> first_delay;  // this sequence's (kept with it, like its rows)
  LatencyHistogram all_delays;           // the whole run's, in windows: fixed size however long the run
  std::vector<bool> decided;
  std::uint64_t spans = 0, sequences = 0, refused = 0, lost = 0;
  std::size_t kinds[3] = {0, 0, 0};
  Dump dump;
  const bool dumping = !p.str("dump").empty();

  // Publishes what `decisions` holds, each span with the header of the message that decided it.
  auto publish = [&](const msg::Header& cause, std::int64_t t_in) {
    for (const auto& d : decisions) {
      for (std::size_t t = d.first; t <= d.last; ++t)
        if (!decided[t]) {
          decided[t] = true;
          first_delay.push_back(d.decided_at - t);
        }
      ++kinds[static_cast<int>(d.kind)];
      auto span = out.loan();
      if (!span) continue;  // counted on the port
      continue_trace(span->hdr, cause, node.stage_id(), t_in);
      msg::clear_end_of_stream(span->hdr);
      span->hdr.label = -1;  // a span has no single ground truth
      span->first_window = windows[d.first];
      span->last_window = windows[d.last];
      span->gesture = d.label;
      span->kind = static_cast<std::uint32_t>(d.kind);
      span->model_version = versions[d.last];
      std::move(span).publish();
      ++spans;
    }
    relabel::apply(decisions, labels);
    decisions.clear();
  };
  auto close_sequence = [&](const msg::Header& cause, std::int64_t t_in) {
    if (!stream || windows.empty()) return;
    std::visit([&](auto& s) { s.finish(decisions); }, *stream);
    publish(cause, t_in);
    labels.resize(windows.size(), -1);
    ++sequences;
    std::size_t kept = 0;
    for (auto l : labels) kept += l >= 0 ? 1 : 0;
    log::info("sequence {} (session {}, recording {}): {} windows, {} kept; first-decision delay p50 {} p99 {} max {} windows",
              sequences, session, recording, windows.size(), kept, quantile(first_delay, 0.5),
              quantile(first_delay, 0.99), quantile(first_delay, 1.0));
    if (dumping) {
      dump.online.insert(dump.online.end(), labels.begin(), labels.end());
      for (auto w : windows) dump.windows.push_back(static_cast<std::int32_t>(w));
      for (auto v : versions) dump.versions.push_back(static_cast<std::int32_t>(v));
      dump.offsets.push_back(static_cast<std::int32_t>(dump.online.size()));
    }
    for (const auto d : first_delay) all_delays.record(static_cast<std::int64_t>(d));
    first_delay.clear();
    windows.clear();
    versions.clear();
    labels.clear();
    decided.clear();
    std::visit([](auto& s) { s.reset(); }, *stream);
  };

  bool end = false;
  while (node.running() && !end) {
    node.wait();
    while (auto pr = in.take()) {
      const bool last = msg::is_end_of_stream(pr->hdr);
      if (pr->n_classes > 0) {
        if (pr->n_classes > msg::max_classes) {
          ++refused;
          continue;
        }
        if (classes == 0) {
          classes = pr->n_classes;
          dump.classes = classes;
          if (method == "heuristic") stream.emplace(std::in_place_index<0>, classes, cfg);
          else stream.emplace(std::in_place_index<1>, classes, mv_half);
        } else if (pr->n_classes != classes) {
          if (refused++ == 0)
            log::error("window {}: {} classes, the stream had {}; refusing such predictions", pr->window_index,
                       pr->n_classes, classes);
          continue;
        }
        const bool boundary = !windows.empty() &&
                              (pr->hdr.session_id != session || (by_recording && pr->hdr.recording_id != recording));
        if (boundary) close_sequence(pr->hdr, pr.t_taken_ns());
        session = pr->hdr.session_id;
        recording = pr->hdr.recording_id;
        if (in.counters().seq.gaps() != lost) {
          log::warn("{} predictions lost before window {}: the sequence continues without them",
                    in.counters().seq.gaps() - lost, pr->window_index);
          lost = in.counters().seq.gaps();
        }
        try {
          std::visit([&](auto& s) { s.push(pr->probabilities, decisions); }, *stream);
        } catch (const Error& e) {
          if (refused++ == 0) log::error("window {}: {}; refusing such predictions", pr->window_index, e.what());
          continue;
        }
        windows.push_back(pr->window_index);
        versions.push_back(pr->model_version);
        decided.push_back(false);
        if (dumping) dump.probs.insert(dump.probs.end(), pr->probabilities, pr->probabilities + classes);
        publish(pr->hdr, pr.t_taken_ns());
      }
      if (last) {
        close_sequence(pr->hdr, pr.t_taken_ns());
        node.end_stream(out, [&](msg::LabelSpan& span) {  // forward the end of stream: an empty span
          continue_trace(span.hdr, pr->hdr, node.stage_id(), pr.t_taken_ns());
          span.hdr.label = -1;
          span.first_window = span.last_window = pr->window_index;
          span.gesture = -1;
          span.kind = myoflow_msg_SPAN_DROPPED;
          span.model_version = pr->model_version;
        });
        end = true;
        break;
      }
    }
  }
  log::info("end of stream: {} sequences, {} spans ({} kept, {} relabeled, {} dropped), {} predictions refused, "
            "{} lost; first-decision delay p50 {} p99 {} max {} windows ({:.0f} / {:.0f} / {:.0f} ms at {} s a hop)",
            sequences, spans, kinds[0], kinds[1], kinds[2], refused, in.counters().seq.gaps(),
            all_delays.quantile(0.5), all_delays.quantile(0.99), all_delays.max(),
            static_cast<double>(all_delays.quantile(0.5)) * hop_s * 1e3,
            static_cast<double>(all_delays.quantile(0.99)) * hop_s * 1e3,
            static_cast<double>(all_delays.max()) * hop_s * 1e3, hop_s);
  if (dumping && end) dump.write(p.str("dump"));
  node.stop();
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-relabel",
                   "Turns the Prediction stream into pseudo-label LabelSpans (stability heuristic or MV) as they are decided.",
                   specs(), run);
}
