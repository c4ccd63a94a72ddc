#pragma once
// The adapt stage's worker: one adaptation at a time on a background thread at a lower CPU
// priority, so the stage keeps taking messages while it trains (docs/selfcal.md).
//
// What a job adapts, and from where (issue 15: adapt to the session being served):
//   - every job starts from the CALIBRATION model (model_file, with its Adam state), never from
//     a model adapted on another donning; earlier sessions join through the replay side only
//     (their windows with the pseudo-labels they were given online);
//   - a first response is AdaBN of the calibration model on the session's first windows: no
//     training, so it serves within seconds of a new donning; its statistics are shrunk towards
//     the calibration's while the session is short (prior_windows), since a few seconds hold
//     only a few gestures; with try_previous the model adapted on the last session is tried the
//     same way beside it, and serves only on better evidence (guard.hpp, choose_first_response);
//   - an adaptation runs the stage's method on the session's windows so far, less the newest
//     `hold_out` share if one is set (by default none: the guard's decisive session test, the
//     class shares, is taken over the whole session anyway, and early in a session the newest
//     windows are what the method most lacks).
// Every candidate is judged by the guard (guard.hpp) against the served model: the source bound
// (weights judged with batch-norm statistics of the source, since each donning has its own) and
// the target evidence on the session's windows. The candidate is not published here; the stage
// does that with the result. Its meta names what it was judged on (extra keys `online_kind`,
// `online_session`, `online_judged_against`: the version served then) and what the guard measured
// (`online_served_*` and `online_candidate_*`: source accuracy, pseudo-label agreement, and on the
// session the class-prior distance, entropy and stability), so that a candidate and any other
// rule can be scored afterwards against ground truth (myoflow eval kanoga-live).

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/adapt/guard.hpp"
#include "myoflow/adapt/online_session.hpp"
#include "myoflow/adapt/registry.hpp"
#include "myoflow/model/adam.hpp"
#include "myoflow/model/model_file.hpp"
#include "myoflow/relabel/stability.hpp"

namespace myoflow::adapt {

struct OnlineConfig {
  std::string method = "scadann-bn";  // a name of registry.hpp, resolved once here
  int max_epochs = 0;              // 0: the method's default
  int patience = 0;
  std::uint64_t seed = 1;
  int nice = 10;                      // of the worker thread (and of the product helper it starts)
  // The worker's scheduling class. idle (SCHED_IDLE): it runs only on a core no live stage
  // wants, and a waking live stage takes the core at once rather than after the worker's slice;
  // batch (SCHED_BATCH) and other (SCHED_OTHER) with `nice`, for comparison.
  enum class Sched { idle, batch, other } sched = Sched::idle;
  // scadann*: the lengths of its relabelling (step 2); unset: the method's own rule (registry.hpp)
  std::optional<relabel::StabilityConfig> heuristic;
  double hop_s = 0.05, window_s = 0.15;  // of the windows (rules in seconds)
  relabel::StabilityConfig evidence;   // the guard's stability measure on held-out windows
  GuardConfig guard;
  bool start_bound = true;  // also bound the source accuracy against the calibration model
  // Batch-norm statistics of a session of n windows are w = n / (n + prior_windows) of the way
  // from the calibration's to the session's (0: all the way, plain AdaBN). The stage sets it to
  // one cycle of the calibration session through its gestures (classes x median hold).
  double prior_windows = 0;
  // What shrunk statistics start from: the model's own (false: the calibration's for a first
  // response), or those of the source windows moved by the session's class-matched offset
  // (true; shifted_source in methods.hpp, also for the methods' batch-norm steps). The offset
  // is estimated without the bias of the few gestures a short session holds, but live it served
  // no better (docs/results.md), so it is not the default.
  bool shifted_prior = false;
  // The calibration session's labels in time order: how far from the prior a run of n windows
  // truly lies (prior_distance_floor), below which the guard's class-share test sees no difference.
  std::vector<std::int32_t> calibration_labels;
  bool target_bn = true;  // re-estimate a trained candidate's batch-norm statistics on the session
  // previous_model=evidence: a first response also tries the model adapted on the last session
  // (keep_previous), with this session's statistics, and serves it instead of the calibration
  // model's only if the guard's class-share evidence says it is better (choose_first_response).
  bool try_previous = true;
};

struct OnlineJob {
  enum class Kind { first_response, adaptation };
  Kind kind = Kind::adaptation;
  Examples train;                   // the session's windows the method sees
  Examples held_out;                // the newest windows, for the guard only (none held out: = train)
  std::vector<std::int32_t> pseudo;  // online pseudo-label per train row (-1 none)
  std::uint64_t version = 0;        // of the candidate
  std::uint64_t rows = 0;           // session windows when it started
  std::uint32_t session = 0;        // the session it adapts to (written into the candidate's meta)
  bool sabotage = false;            // test hook: the candidate is broken on purpose
  // Filled by OnlineAdapter::start, so that the worker reads nothing the stage may change:
  model::ModelFile served;                   // the model it is judged against
  std::optional<model::ModelFile> previous;  // first response, try_previous: the last session's model
};

/// The job of `kind` on the session so far (its windows, their online pseudo-labels). For an
/// adaptation the newest share `hold_out` (in [0, 1)) of the windows is the guard's evidence, and
/// the method never sees it; a first response, or a job with no window held out, is judged on
/// the windows it sees.
OnlineJob job_on(const OnlineSession& session, OnlineJob::Kind kind, double hold_out, std::uint64_t version);

struct OnlineResult {
  bool failed = false;
  std::string error;
  GuardVerdict verdict;
  GuardMeasures measures;
  model::ModelFile candidate;
  model::AdamState optimizer;
  double seconds = 0;
  std::string summary;
  // A first response that tried the last session's model: the one not chosen, and why (the
  // stage keeps it among the rejected, so that the choice can be scored afterwards).
  std::optional<model::ModelFile> alternative;
  std::string alternative_reason;   // which serves, and why (one sentence)
  std::string alternative_verdict;  // the guard's, on the last session's model against the calibration's
};

class OnlineAdapter {
 public:
  /// calibration_path: where the calibration model was read (its optimiser <path>.adam is
  /// resumed). served: the model in service now (the calibration model or a stored one).
  OnlineAdapter(OnlineConfig cfg, model::ModelFile calibration, std::string calibration_path, model::ModelFile served,
                Dataset source_train, Dataset source_val);
  ~OnlineAdapter();
  OnlineAdapter(const OnlineAdapter&) = delete;
  OnlineAdapter& operator=(const OnlineAdapter&) = delete;

  bool busy() const { return thread_.joinable(); }
  bool done() const { return done_.load(); }
  const model::ModelFile& served() const { return served_; }
  std::uint64_t version() const { return served_.meta.model_version; }
  /// The calibration model's accuracy on the held-out source (batch-norm of the source).
  double start_accuracy() const { return start_accuracy_; }
  std::size_t source_windows() const { return source_train_.size() + source_val_.size(); }

  void start(OnlineJob job);
  /// Waits for the running job and returns its result.
  OnlineResult collect();
  /// The candidate of `r` is now served.
  void accept(const OnlineResult& r) {
    served_ = r.candidate;
    serving_calibration_ = false;
  }
  /// A new donning: the calibration model, as the next version, is what serves until the first
  /// response (a model adapted to another donning is no better a guess). Only while no job runs.
  const model::ModelFile& serve_calibration();
  /// A new session: the served model, if adapted on the session that ended, becomes the one a
  /// first response also tries (try_previous); forget_previous: there is none. Only while no job runs.
  void keep_previous() { previous_ = served_; }
  void forget_previous() { previous_.reset(); }
  /// Whether the served weights and statistics are the calibration model's.
  bool serves_calibration() const { return serving_calibration_; }
  /// The running job stops at its next epoch (its result is failed, "stopped").
  void abort() { abort_ = true; }
  /// An earlier session's pseudo-labelled windows join the replay side; only while no job runs.
  void add_replay(Dataset d);
  std::size_t replay_windows() const;

 private:
  struct Aborted {};
  void work(OnlineJob job);
  double source_accuracy_own_bn(const model::ModelFile& m) const;

  OnlineConfig cfg_;
  const Method& method_;
  model::ModelFile calibration_;
  std::string calibration_path_;
  model::ModelFile served_;
  std::optional<model::ModelFile> previous_;
  Dataset source_train_, source_val_;
  std::vector<Dataset> replay_;
  std::vector<double> prior_;
  double start_accuracy_ = -1;
  bool serving_calibration_ = false;
  std::thread thread_;
  std::atomic<bool> done_{false}, abort_{false};
  OnlineResult result_;
};

}  // namespace myoflow::adapt
