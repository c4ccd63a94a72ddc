// myoflow-adapt: the background self-calibration of the online loop (docs/selfcal.md).
//
//   myoflow-adapt source=<extract folder> model_file=<model.myom> store=<dir> policy=start:20,every:30
//
// Takes the session's unlabelled windows (`features`), the served predictions (`predictions`)
// and the online pseudo-labels (`labels`, LabelSpans from myoflow-relabel) and keeps them in an
// append-only session store (adapt/online_session.hpp, adapt/store.hpp). At a new session it
// serves, first, the calibration model with the session's batch-norm statistics, from one hold of
// the calibration session on (first_response_s; or the last session's adapted model, if the
// evidence says it is better: previous_model), then by policy (adapt/policy.hpp) adaptations of
// the calibration model on the session so far, on a worker thread at a lower CPU priority
// (adapt/online_adapter.hpp). This file reads the parameters and moves the messages;
// adapt/online_loop.hpp is the behaviour. Each candidate must pass the guard (adapt/guard.hpp:
// the source bound and label-free evidence on the session's windows); a rejected one is kept
// in <store>/rejected/, an accepted one in <store>/models/ (adapt/model_store.hpp) and
// published on `model` as a ModelUpdate for infer to swap in.
// A restart resumes from the store and serves the newest accepted model.

#include <algorithm>
#include <cstdint>
#include <optional>
#include <vector>

#include "myoflow/adapt/online_loop.hpp"
#include "myoflow/adapt/stage_params.hpp"
#include "myoflow/model/update.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

// A ModelUpdate carrying `bytes` (which fit); false if no chunk could be loaned.
bool publish(Node& node, Publisher<msg::ModelUpdate>& out, const std::vector<std::uint8_t>& bytes, std::uint64_t v) {
  auto u = out.loan();
  if (!u) return false;
  start_trace(u->hdr, 0, now_ns(), -1, node.stage_id(), now_ns());
  model::fill_update(*u, bytes, v);
  std::move(u).publish();
  return true;
}


void run(Node& node) {
  const Params& p = node.params();
  auto features_in = node.subscriber<msg::FeatureFrame>("features");
  auto predictions_in = node.subscriber<msg::Prediction>("predictions");
  auto labels_in = node.subscriber<msg::LabelSpan>("labels");
  auto model_out = node.publisher<msg::ModelUpdate>("model");
  adapt::OnlineLoop loop(
      adapt::loop_config(p), [&](const std::vector<std::uint8_t>& bytes, std::uint64_t v) { return publish(node, model_out, bytes, v); },
      [&] { return model_out.has_subscribers(); });
  std::optional<Publisher<msg::LoopEvent>> events_out;
  if (!p.str("events").empty()) {
    // A watcher's port: on a node without iceoryx it rides DDS rather than stop the node.
    PortConfig ec = p.port("events");
    if (!p.flag("iox")) ec.backend = Backend::dds;
    ec.history = 16;  // a watcher that attaches later (myoflow monitor) still sees the last steps
    events_out.emplace(node.transport().publisher<msg::LoopEvent>(ec, node.stage_id()));
    loop.on_event([&](const msg::LoopEvent& e) {
      if (auto m = events_out->loan()) {  // none free: the event is dropped, and counted by the port
        *m = e;
        const std::int64_t t = now_ns();
        start_trace(m->hdr, 0, t, -1, node.stage_id(), t);
        m->hdr.session_id = e.hdr.session_id;
        std::move(m).publish();
      }
    });
  }
  node.ready();

  using Input = adapt::OnlineLoop::Input;
  bool features_end = false, predictions_end = false, labels_end = false;
  std::int64_t features_end_ns = 0;
  const auto end_wait_ns = static_cast<std::int64_t>(p.real("end_wait_s") * 1e9);
  while (node.running()) {
    node.wait();
    while (auto f = features_in.take()) {
      if (msg::is_end_of_stream(f->hdr)) {
        features_end = true;
        features_end_ns = now_ns();
      }
      if (loop.window(*f) == Input::refused) features_in.refuse();
    }
    while (auto pr = predictions_in.take()) {
      if (msg::is_end_of_stream(pr->hdr)) predictions_end = true;
      loop.prediction(*pr);
    }
    while (auto s = labels_in.take()) {
      if (msg::is_end_of_stream(s->hdr)) {
        labels_end = true;
        continue;
      }
      if (loop.span(*s) == Input::refused) labels_in.refuse();
    }
    // The end: the features' end of stream, and the others' or end_wait_s after it.
    if (features_end && ((predictions_end && labels_end) || now_ns() - features_end_ns > end_wait_ns)) {
      loop.end_of_stream([&] {
        node.wait(50'000'000);
        return node.running();
      });
      break;
    }
    loop.step();
  }
  loop.close();
  loop.print_summary(node.name());
  node.stop();
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-adapt",
                   "Keeps the session on disk, adapts the model in the background, guards and publishes it.", adapt::stage_params(),
                   run);
}
