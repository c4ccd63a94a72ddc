// The adapt stage's parameters and the loop configuration they give (stage_params.hpp).

#include "myoflow/adapt/stage_params.hpp"

#include "myoflow/adapt/policy.hpp"
#include "myoflow/adapt/registry.hpp"
#include "myoflow/adapt/session_tracker.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

using runtime::ParamChoice;
using runtime::ParamSpec;
using runtime::Params;
using runtime::Range;
using runtime::port_params;

namespace {

// The registry's methods (adapt/registry.hpp), so that a graph naming another is refused by
// `myoflow graph check`.
std::vector<ParamChoice> method_choices() {
  std::vector<ParamChoice> c;
  for (const Method& m : methods()) c.push_back({std::string(m.name), std::string(m.description)});
  return c;
}

}  // namespace

std::vector<ParamSpec> stage_params() {
  auto s = port_params("features", "features", "input topic of FeatureFrames (the session's windows)", "in", "FeatureFrame");
  auto pr = port_params("predictions", "predictions", "input topic of the served Predictions", "in", "Prediction");
  auto lb = port_params("labels", "labels", "input topic of LabelSpans (online pseudo-labels)", "in", "LabelSpan");
  auto out = port_params("model", "model", "output topic of accepted ModelUpdates", "out", "ModelUpdate");
  auto ev = port_params("events", "events", "output topic of LoopEvents (each step of the loop, for the web monitor; over DDS on "
                        "a node with iox=false); empty: none", "out", "LoopEvent");
  for (auto* v : {&pr, &lb, &out, &ev}) s.insert(s.end(), v->begin(), v->end());
  s.insert(s.end(), {
      {"source", "", "labelled source data: a folder written by myoflow extract (<set>.npy, labels.npy, windows.npy)", true},
      {"model_file", "", "the model in service at the start (its optimiser state <model>.adam is used if there)", true},
      ParamSpec::flag("allow_untrusted_model", false,
                      "load model_file and the store's models even where another user could have written them "
                      "(docs/reliability.md)"),
      {"store", "adapt-store", "directory of the session store, accepted models (models/) and rejected ones (rejected/)"},
      ParamSpec::integer("store_max_bytes", 0, Range::at_least(0),
                         "quota of the session store file; 0 = none (a full disk is reported the same way)"),
      ParamSpec::choice("method", "scadann-bn", method_choices(),
                        "adaptation, every one from model_file (docs/adaptation.md; myoflow adapt --help)"),
      {"policy", "start:20,every:30", "within the served session: start:<s>,every:<s> or every:<s> (seconds of its data); "
                                      "end (at end of stream); command (<store>/adapt.now appears); session (at the end "
                                      "of each session, served on the next: for comparison)"},
      {"first_response_s", "hold",
       "when a new session's first response comes (the calibration model with batch-norm statistics of the "
       "session): hold, after one median hold of the calibration session (the session's first whole gesture); "
       "or after this many seconds of the session's data; 0 = none"},
      ParamSpec::choice("first_response_again", "hold",
                        {{"hold", "after each median hold of the calibration session (one gesture more) until the "
                                  "session is one cycle through the gestures long, then each time it has doubled"},
                         {"doubling", "each time the session has doubled (5, 10, 20 s ...)"}},
                        "until an adapted model serves, when the first response is estimated again"),
      ParamSpec::choice("previous_model", "evidence",
                        {{"never", "a first response is always the calibration model's"},
                         {"evidence", "it also tries the model adapted on the last session, and serves that one if "
                                      "the guard's class-share evidence on the session's first windows says it is better"}},
                        "at a new session, whether the model adapted on the last one may serve it (online_adapter.hpp)"),
      ParamSpec::choice("detect_sessions", "auto",
                        {{"auto", "while the stream's session id is 0 (a source that names none)"},
                         {"true", "always"},
                         {"false", "never"}},
                        "detect a new donning without a new session id (adapt/session_detector.hpp): the input "
                        "statistics shift, and it counts as a new session"),
      ParamSpec::flag("reset_on_session", true, "at a new session, serve the calibration model again until the first response"),
      ParamSpec::real("hold_out", 0, Range{0, 1, false, true},
                      "newest share of the session's windows kept from the method, for the guard's stability and "
                      "entropy measures; 0: none (the method sees every window; measured better, docs/results.md)"),
      ParamSpec::flag("bn_shrinkage", true,
                      "shrink a short session's batch-norm statistics towards the calibration's (false: AdaBN)"),
      ParamSpec::choice("bn_prior", "own",
                        {{"own", "the model's own: the calibration's for a first response"},
                         {"shifted", "the source windows moved by the session's offset, estimated class by class "
                                     "(adapt/methods.hpp, shifted_source); measured no better (docs/results.md)"}},
                        "what a short session's shrunk batch-norm statistics start from (with bn_shrinkage)"),
      ParamSpec::flag("target_bn", true, "re-estimate a trained candidate's batch-norm statistics on the session"),
      ParamSpec::integer("min_windows", 100, Range::at_least(1), "fewest session windows to adapt on"),
      ParamSpec::integer("max_epochs", 0, Range::at_least(0), "epochs per training phase; 0 = the method's default"),
      ParamSpec::integer("patience", 0, Range::at_least(0), "early-stopping patience; 0 = the method's default"),
      ParamSpec::integer("seed", 1, Range::at_least(0), "seed of the adaptation and of the source validation split"),
      ParamSpec::integer("nice", 10, Range::closed(0, 19),
                         "nice increment of the training thread (lower CPU priority than the live path)"),
      ParamSpec::choice("train_sched", "idle",
                        {{"idle", "SCHED_IDLE: only the CPU time no live stage wants"},
                         {"batch", "SCHED_BATCH, with nice"},
                         {"other", "SCHED_OTHER, with nice (the default class)"}},
                        "scheduling class of the training thread"),
      ParamSpec::real("guard_max_drop", 0.05, Range::closed(0, 1),
                      "source validation accuracy may drop by at most this (absolute) below the served model and below "
                      "the starting model (model_file)"),
      ParamSpec::flag("guard_start_bound", true,
                      "also bound the drop against the starting model (false: only against the served one)"),
      ParamSpec::real("guard_min_agreement", 0.5, Range::closed(0, 1),
                      "the candidate must agree with at least this share of the kept pseudo-labels"),
      ParamSpec::real("guard_min_class_ratio", 0.5, Range::closed(0, 1),
                      "it must predict at least this share of the classes the current model predicts"),
      ParamSpec::real("guard_max_stability_drop", 1, Range::closed(0, 1),
                      "on the held-out session windows, the share the stability heuristic keeps may fall by at most "
                      "this below the served model's (1: measured, not used; docs/selfcal.md)"),
      ParamSpec::real("guard_max_prior_increase", 0, Range::closed(0, 1),
                      "and the distance of the predicted class shares to the calibration prior (total variation) may "
                      "grow by at most this (distances below the calibration's floor count as equal)"),
      ParamSpec::real("guard_val_fraction", 0.1, Range::open(0, 1),
                      "share of the source held out (never trained on) for the guard"),
      ParamSpec::real("threshold", 0.65, Range::open(0, 1),
                      "scadann: stability threshold of its own relabelling (0.85 for 7 classes)"),
      ParamSpec::real("window_s", 1.5, Range::above(0), "scadann: stability window of its own relabelling"),
      ParamSpec::real("max_unstable_s", 2, Range::at_least(0), "scadann: longest instability its relabelling keeps"),
      ParamSpec::real("look_back_s", 0.5, Range::at_least(0), "scadann: look-back of its relabelling"),
      ParamSpec::real("end_wait_s", 5, Range::at_least(0),
                      "after the features' end of stream, wait this long for the other inputs' ends"),
      ParamSpec::choice("fault", "none",
                        {{"none", "no fault"},
                         {"bad_model", "every candidate is broken"},
                         {"bad_first", "the session's first candidate is broken"}},
                        "test hook"),
  });
  return s;
}

OnlineLoopConfig loop_config(const Params& p) {
  OnlineLoopConfig c;
  c.store_dir = p.str("store");
  c.store_max_bytes = static_cast<std::uint64_t>(p.integer("store_max_bytes"));
  c.model_file = p.str("model_file");
  c.trust = p.flag("allow_untrusted_model") ? model::Trust::any : model::Trust::checked;
  c.source_dir = p.str("source");
  c.guard_val_fraction = p.real("guard_val_fraction");
  c.detect = parse_detect(p.str("detect_sessions"));
  c.reset_on_session = p.flag("reset_on_session");
  c.bn_shrinkage = p.flag("bn_shrinkage");
  c.hold_out = p.real("hold_out");
  if (const std::string& first = p.str("first_response_s"); first != "hold") {
    try {
      c.first_response_s = p.real("first_response_s");
    } catch (const Error&) {
      throw Error(Exit::usage, "first_response_s={} is neither hold nor a number of seconds", first);
    }
  }
  c.first_again = p.str("first_response_again") == "doubling" ? FirstResponses::Again::doubling : FirstResponses::Again::hold;
  c.min_windows = static_cast<std::uint64_t>(p.integer("min_windows"));
  c.policy = parse_policy(p.str("policy"));
  c.fault = p.str("fault");
  c.threshold = p.real("threshold");
  c.window_s = p.real("window_s");
  c.max_unstable_s = p.real("max_unstable_s");
  c.look_back_s = p.real("look_back_s");
  OnlineConfig& o = c.online;
  o.method = p.str("method");
  o.max_epochs = static_cast<int>(p.integer("max_epochs"));
  o.patience = static_cast<int>(p.integer("patience"));
  o.seed = static_cast<std::uint64_t>(p.integer("seed"));
  o.nice = static_cast<int>(p.integer("nice"));
  o.sched = p.str("train_sched") == "idle"    ? OnlineConfig::Sched::idle
            : p.str("train_sched") == "batch" ? OnlineConfig::Sched::batch
                                              : OnlineConfig::Sched::other;
  o.guard.max_drop = p.real("guard_max_drop");
  o.guard.min_agreement = p.real("guard_min_agreement");
  o.guard.min_class_ratio = p.real("guard_min_class_ratio");
  o.guard.max_stability_drop = p.real("guard_max_stability_drop");
  o.guard.max_prior_increase = p.real("guard_max_prior_increase");
  o.target_bn = p.flag("target_bn");
  o.try_previous = p.str("previous_model") == "evidence";
  o.shifted_prior = p.str("bn_prior") == "shifted";
  o.start_bound = p.flag("guard_start_bound");
  return c;
}

}  // namespace myoflow::adapt
