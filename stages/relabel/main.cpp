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
// is logged per sequence and at the end. The sequencing, the spans and the dump:
// relabel/online_relabeller.hpp.

#include <cmath>

#include "myoflow/relabel/stage_params.hpp"
#include "myoflow/relabel/online_relabeller.hpp"
#include "myoflow/relabel/stability.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

void run(Node& node) {
  const Params& p = node.params();
  const std::string method = p.str("method"), scope = p.str("scope");
  const double hop_s = p.real("hop_s");
  relabel::OnlineRelabelConfig rc;
  rc.method = method == "heuristic" ? relabel::OnlineRelabelConfig::Method::heuristic
                                    : relabel::OnlineRelabelConfig::Method::mv;
  rc.heuristic = relabel::stability_config_from_seconds(p.real("window_s"), p.real("max_unstable_s"),
                                                        p.real("look_back_s"), hop_s, p.real("threshold"),
                                                        p.flag("look_back"));
  const double mv_h = std::round(p.real("mv_half_window_s") / hop_s);
  if (!(mv_h >= 1 && mv_h < 1e9)) throw Error(Exit::usage, "mv_half_window_s is under one hop of {} s", hop_s);
  rc.mv_half_window = static_cast<std::size_t>(mv_h);
  rc.by_recording = scope == "recording";
  rc.keep_dump = !p.str("dump").empty();
  relabel::OnlineRelabeller relabeller(rc);
  const auto& cfg = rc.heuristic;

  auto in = node.subscriber<msg::Prediction>("in");
  auto out = node.publisher<msg::LabelSpan>("out");
  node.wait_for_subscribers(out);
  if (method == "heuristic")
    log::info("stability heuristic: W {} windows, theta {}, L {}, look-back {}, per {}", cfg.window, cfg.threshold,
              cfg.max_unstable, cfg.look_back ? fmt::format("{}", cfg.look_back_segments) : std::string("off"), scope);
  else
    log::info("multiple votes: half-window {} windows, per {}", rc.mv_half_window, scope);
  node.ready();

  std::vector<relabel::Span> spans;
  std::uint64_t refused = 0, lost = 0;
  // Publishes the spans decided by the message `cause` (taken at t_in), each with its header.
  auto publish = [&](const msg::Header& cause, std::int64_t t_in) {
    for (const relabel::Span& d : spans) {
      auto span = out.loan();
      if (!span) continue;  // counted on the port
      continue_trace(span->hdr, cause, node.stage_id(), t_in);
      msg::clear_end_of_stream(span->hdr);
      span->hdr.label = -1;  // a span has no single ground truth
      span->first_window = d.first_window;
      span->last_window = d.last_window;
      span->gesture = d.gesture;
      span->kind = static_cast<std::uint32_t>(d.kind);
      span->model_version = d.model_version;
      std::move(span).publish();
    }
    spans.clear();
    for (const auto& q : relabeller.take_finished())
      log::info("sequence {} (session {}, recording {}): {} windows, {} kept; first-decision delay p50 {} p99 {} max {} "
                "windows", q.index, q.session, q.recording, q.windows, q.kept, q.delay_p50, q.delay_p99, q.delay_max);
  };

  bool end = false;
  while (node.running() && !end) {
    node.wait();
    while (auto pr = in.take()) {
      const bool last = msg::is_end_of_stream(pr->hdr);
      if (pr->n_classes > 0) {
        if (in.counters().seq.gaps() != lost) {
          log::warn("{} predictions lost before window {}: the sequence continues without them",
                    in.counters().seq.gaps() - lost, pr->window_index);
          lost = in.counters().seq.gaps();
        }
        try {
          if (pr->n_classes > msg::max_classes)
            throw Error(Exit::data, "window {}: {} classes, a Prediction holds at most {}", pr->window_index,
                        pr->n_classes, msg::max_classes);
          relabeller.push({pr->probabilities, pr->n_classes}, pr->window_index, pr->model_version, pr->hdr.session_id,
                          pr->hdr.recording_id, spans);
        } catch (const Error& e) {
          if (refused++ == 0) log::error("{}; refusing such predictions (counted, the first logged)", e.what());
        }
        publish(pr->hdr, pr.t_taken_ns());  // a refused row may still have closed the sequence before it
      }
      if (last) {
        relabeller.finish(spans);
        publish(pr->hdr, pr.t_taken_ns());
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
  using relabel::DecisionKind;
  const auto& delays = relabeller.delays();
  const std::uint64_t kept = relabeller.spans(DecisionKind::kept), relabeled = relabeller.spans(DecisionKind::relabeled),
                      dropped = relabeller.spans(DecisionKind::dropped);
  log::info("end of stream: {} sequences, {} spans ({} kept, {} relabeled, {} dropped), {} predictions refused, "
            "{} lost; first-decision delay p50 {} p99 {} max {} windows ({:.0f} / {:.0f} / {:.0f} ms at {} s a hop)",
            relabeller.sequences(), kept + relabeled + dropped, kept, relabeled, dropped, refused, in.counters().seq.gaps(),
            delays.quantile(0.5), delays.quantile(0.99), delays.max(),
            static_cast<double>(delays.quantile(0.5)) * hop_s * 1e3,
            static_cast<double>(delays.quantile(0.99)) * hop_s * 1e3, static_cast<double>(delays.max()) * hop_s * 1e3,
            hop_s);
  if (rc.keep_dump && end) relabeller.write_dump(p.str("dump"));
  node.stop();
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-relabel",
                   "Turns the Prediction stream into pseudo-label LabelSpans (stability heuristic or MV) as they are decided.",
                   relabel::stage_params(), run);
}
