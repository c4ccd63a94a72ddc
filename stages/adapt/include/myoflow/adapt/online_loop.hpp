#pragma once
// The adapt stage's behaviour, without its transport (docs/selfcal.md). The stage's main takes
// the messages and hands them here; this class keeps the served session in memory and in its
// store, knows when a new session begins, runs the first response and the adaptations the policy
// asks for on the worker (online_adapter.hpp), saves every candidate with the guard's verdict
// (model_store.hpp) and hands the accepted ones to `publish`. Each step it takes (a new session,
// a job started, a candidate published, rejected or failed) also goes to on_event() as a
// LoopEvent, for whoever watches the loop (the web monitor); nothing acts on those.
//
//   adapt::OnlineLoop loop(cfg, [&](const auto& bytes, std::uint64_t v) { return publish(bytes, v); },
//                          [&] { return model_out.has_subscribers(); });
//   while (running) {
//     for (each FeatureFrame f) if (loop.window(f) == adapt::OnlineLoop::Input::refused) features_in.refuse();
//     for (each Prediction p) loop.prediction(p);
//     for (each LabelSpan s) if (loop.span(s) == adapt::OnlineLoop::Input::refused) labels_in.refuse();
//     loop.step();
//   }
//   loop.end_of_stream(wait);  loop.close();  loop.print_summary(name);
//
// At a new session the calibration model serves again (reset_on_session), then the first
// response after its first whole gesture (first_response_s: its batch-norm statistics, estimated
// again as the session shows more gestures until an adapted model serves: FirstResponses; or
// the last session's adapted model with them, if the evidence says it is better:
// previous_model), then the policy's adaptations of the calibration model on the session so
// far. A restart resumes from the store:
// the session, the earlier sessions' pseudo-labelled windows (the replay side), and the newest
// accepted model. Single-threaded: call everything from one thread (the worker is internal).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/adapt/online_adapter.hpp"
#include "myoflow/adapt/policy.hpp"
#include "myoflow/adapt/session_tracker.hpp"
#include "myoflow/model/model_file.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::adapt {

/// What the stage's parameters say (stages/adapt/main.cpp documents each).
struct OnlineLoopConfig {
  std::string store_dir = "adapt-store";
  std::uint64_t store_max_bytes = 0;     // 0: no quota
  std::string model_file;                // the calibration model, where every adaptation starts
  model::Trust trust = model::Trust::checked;
  std::string source_dir;                // the labelled calibration session (myoflow extract)
  double guard_val_fraction = 0.1;       // of the source, held out for the guard
  Detect detect = Detect::automatic;
  bool reset_on_session = true;
  bool bn_shrinkage = true;
  double hold_out = 0;                   // [0, 1): the newest share kept from the method
  // Seconds of a new session's data before its first response; none: one median hold of the
  // calibration session (the first whole gesture); 0: no first response.
  std::optional<double> first_response_s;
  // Until an adapted model serves, when the first response is estimated again (policy.hpp).
  FirstResponses::Again first_again = FirstResponses::Again::hold;
  std::uint64_t min_windows = 100;
  Policy policy;
  std::string fault = "none";            // test hook: none, bad_model, bad_first
  // scadann's (and scadann-reference's) own relabelling, in seconds and its threshold
  double threshold = 0.65, window_s = 1.5, max_unstable_s = 2, look_back_s = 0.5;
  // The worker's method, epochs, seed, nice and guard. Its hop, window and heuristic fields are
  // filled from the calibration model here.
  OnlineConfig online;
};

class OnlineLoop {
 public:
  /// Sends an accepted model's bytes as version v; false if it could not (no chunk to loan).
  using Publish = std::function<bool(const std::vector<std::uint8_t>& bytes, std::uint64_t version)>;

  /// Loads the calibration model, the source and the store, and resumes. Throws Error(usage or
  /// data) naming what does not fit.
  OnlineLoop(OnlineLoopConfig cfg, Publish publish, std::function<bool()> has_subscribers);
  ~OnlineLoop();
  /// Where each LoopEvent goes from now on (none by default).
  using Notify = std::function<void(const msg::LoopEvent&)>;
  void on_event(Notify notify);
  OnlineLoop(const OnlineLoop&) = delete;
  OnlineLoop& operator=(const OnlineLoop&) = delete;

  enum class Input { taken, ignored, refused };  // refused: bad values, counted (live_input.hpp)
  Input window(const msg::FeatureFrame& f);
  void prediction(const msg::Prediction& p);
  Input span(const msg::LabelSpan& s);
  /// Once per wake-up: syncs the store every second, collects a finished job, starts what is due.
  void step();
  /// The stream has ended: waits for the running job (`wait` waits a little and says whether the
  /// node still runs), then runs the end-of-stream adaptation of the end and session policies.
  void end_of_stream(const std::function<bool()>& wait);
  /// Stops a running job and syncs the store; then the summary is final.
  void close();
  /// The summary on stdout (the launcher's <node>.out): each adaptation's outcome, the live path.
  void print_summary(std::string_view node_name) const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace myoflow::adapt
