// The adapt stage's behaviour (online_loop.hpp): set-up and resume, the session's windows and
// labels into memory and the store, new sessions, jobs and their outcomes.

#include "myoflow/adapt/online_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <optional>

#include <fmt/format.h>

#include "myoflow/adapt/extracted.hpp"
#include "myoflow/adapt/heuristic_rule.hpp"
#include "myoflow/adapt/live_input.hpp"
#include "myoflow/adapt/model_store.hpp"
#include "myoflow/adapt/online_session.hpp"
#include "myoflow/adapt/store.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/schedule.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/latency_histogram.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::adapt {

namespace fs = std::filesystem;
using runtime::now_ns;

namespace {

// The labelled windows of a folder written by `myoflow extract`, as class indices of `classes`.
Dataset load_source(const std::string& dir, const std::string& set, const std::vector<std::int32_t>& classes) {
  Extracted e = read_extracted(dir, set);
  Dataset d = kept(e.data, class_indices(e.data.y, classes));
  if (d.size() == 0) throw Error(Exit::data, "{}: no window has a label that is one of the model's classes", dir);
  check(d, classes.size(), dir.c_str());
  return d;
}

// n characters of text into a fixed, NUL-terminated field (cut to fit).
template <std::size_t N> void put_text(char (&field)[N], std::string_view text) {
  const std::size_t n = std::min(text.size(), N - 1);
  std::memcpy(field, text.data(), n);
  field[n] = '\0';
}

// A latency quantile in microseconds.
double micros(const runtime::LatencyHistogram& h, double q) { return static_cast<double>(h.quantile(q)) / 1e3; }

}  // namespace

struct OnlineLoop::State {
  OnlineLoopConfig cfg;
  Publish publish;
  std::function<bool()> has_subscribers;
  Notify notify;
  ModelStore models;
  model::ModelFile calibration;
  std::vector<std::int32_t> classes;
  std::uint32_t set_id = 0;
  std::size_t input_size = 0;
  double hop_s = 0.05;
  FirstResponses first_plan;  // when a new session's first responses are due (policy.hpp)
  std::string trigger_file;      // <store>/adapt.now: adapt now (the command policy, the web monitor)
  std::unique_ptr<OnlineAdapter> adapter;
  std::optional<SessionTracker> tracker;
  OnlineSession session;
  std::optional<SessionStore> store;
  WindowNumbering numbering;

  std::uint64_t store_failures = 0, other_sets = 0, accepted = 0, rejected = 0, failed = 0, jobs = 0;
  std::uint64_t bad_windows = 0, bad_spans = 0;
  bool store_full_logged = false;
  std::int64_t next_sync = 0;
  std::vector<Dataset> pending_replay;  // finished sessions, for the replay side once no job runs
  std::int64_t session_start_ns = 0;    // wall clock of the session's first window in this run
  std::vector<std::string> outcomes;    // one line per adaptation, for the summary
  std::string job_what;                 // of the running job: what triggered it, on how many windows
  std::uint32_t job_session = 0;
  std::uint64_t job_rows = 0;
  std::uint64_t first_responses = 0, adaptations_started = 0;
  bool job_first = false;
  bool adapted_serves = false;  // an adapted (not first-response) model of this session serves
  // The live path's latency, from the traces the predictions carry: [0] idle, [1] adapting.
  runtime::LatencyHistogram e2e[2], infer_compute[2];

  State(OnlineLoopConfig c, Publish p, std::function<bool()> subscribers)
      : cfg(std::move(c)), publish(std::move(p)), has_subscribers(std::move(subscribers)), models(cfg.store_dir) {}

  void put(std::uint8_t type, const RecordWriter& w) {
    if (!store) return;
    try {
      store->append(type, w.bytes);
    } catch (const Error& e) {
      ++store_failures;
      if (!store_full_logged) {
        log::error("session store: {}; the session goes on in memory only (the live path is not affected)", e.what());
        store_full_logged = true;
      }
    }
  }

  /// A LoopEvent of `kind` for the current session, to notify (if set).
  msg::LoopEvent event(std::uint32_t kind, std::uint64_t version, std::string_view text) const {
    msg::LoopEvent e{};
    e.hdr.schema_version = msg::schema_version;
    e.hdr.session_id = session.id;
    e.hdr.label = -1;
    e.kind = kind;
    e.version = version;
    e.served_version = adapter->version();
    e.windows = session.windows.size();
    e.session_s = session_start_ns > 0 ? static_cast<double>(now_ns() - session_start_ns) / 1e9 : 0;
    e.start_accuracy = e.served_accuracy = e.candidate_accuracy = e.agreement = -1;
    put_text(e.text, text);
    return e;
  }
  void tell(const msg::LoopEvent& e) const {
    if (notify) notify(e);
  }
  void tell_result(std::uint32_t kind, const OnlineResult& r, std::string_view text) const {
    msg::LoopEvent e = event(kind, r.failed ? adapter->version() + 1 : r.candidate.meta.model_version, text);
    put_text(e.method, job_first ? "adabn" : cfg.online.method);
    e.windows = job_rows;
    e.seconds = r.seconds;
    const GuardMeasures& m = r.measures;
    if (!r.failed) {
      e.start_accuracy = m.start_source_accuracy;
      e.served_accuracy = m.current_source_accuracy;
      e.candidate_accuracy = m.candidate_source_accuracy;
      e.agreement = m.agreement;
      e.served_classes = static_cast<std::uint32_t>(m.current_classes);
      e.candidate_classes = static_cast<std::uint32_t>(m.candidate_classes);
    }
    tell(e);
  }

  bool start_job(const char* why, OnlineJob::Kind kind);
  void finish_job();
  void new_session(std::uint32_t sid);
};

bool OnlineLoop::State::start_job(const char* why, OnlineJob::Kind kind) {
  const std::uint64_t need = kind == OnlineJob::Kind::first_response ? 1 : cfg.min_windows;
  if (adapter->busy() || session.windows.size() < need) return false;
  for (auto& d : pending_replay) adapter->add_replay(std::move(d));
  pending_replay.clear();
  const bool first = kind == OnlineJob::Kind::first_response;
  OnlineJob job = job_on(session, kind, cfg.hold_out, adapter->version() + 1);
  // bad_first: the session's first adaptation, counted in the store, so a restart does not repeat it.
  job.sabotage = !first && (cfg.fault == "bad_model" || (cfg.fault == "bad_first" && session.adaptations == 0));
  ++jobs;
  if (first) {
    session.first_response_at = job.rows;
    put(record_first_response, adaptation_record(job.rows, job.version));
  } else {
    ++session.adaptations;
    session.adapted_at = job.rows;
    put(record_adaptation, adaptation_record(job.rows, job.version));
  }
  const std::uint64_t nth = first ? ++first_responses : ++adaptations_started;
  log::info("{} {} ({}): {} on {} windows of session {} (the newest {} held out for the guard; {} pseudo-labelled "
            "online), {} replayed windows of earlier sessions, candidate v{}, {:.1f} s into the session",
            first ? "first response" : "adaptation", nth, why, first ? "adabn" : cfg.online.method, job.rows, session.id,
            job.rows - job.train.size(),
            std::count_if(job.pseudo.begin(), job.pseudo.end(), [](std::int32_t v) { return v >= 0; }),
            adapter->replay_windows(), job.version, static_cast<double>(now_ns() - session_start_ns) / 1e9);
  job_what = fmt::format("session {}: {} on {} windows", session.id, why, job.rows);
  job_session = session.id;
  job_first = first;
  job_rows = job.rows;
  msg::LoopEvent e = event(myoflow_msg_LOOP_STARTED, job.version, job_what);
  put_text(e.method, first ? "adabn" : cfg.online.method);
  e.windows = job.rows;
  adapter->start(std::move(job));
  tell(e);
  return true;
}

void OnlineLoop::State::finish_job() {
  OnlineResult r = adapter->collect();
  if (r.alternative) {
    const std::string base =
        models.save_rejected(*r.alternative, r.alternative_reason + "\n" + r.alternative_verdict, r.summary);
    log::info("first response v{}: {}; the one not chosen is kept as {}.myom", r.candidate.meta.model_version,
              r.alternative_reason, base);
    outcomes.push_back(fmt::format("{}: {}", job_what, r.alternative_reason));
  }
  if (r.failed) {
    ++failed;
    log::error("adaptation failed after {:.1f} s: {}; v{} keeps serving", r.seconds, r.error, adapter->version());
    outcomes.push_back(fmt::format("{}: failed after {:.1f} s: {}", job_what, r.seconds, r.error));
    tell_result(myoflow_msg_LOOP_FAILED, r, r.error);
    return;
  }
  const std::uint64_t v = r.candidate.meta.model_version;
  if (!r.verdict.accepted) {
    ++rejected;
    const std::string base = models.save_rejected(r.candidate, r.verdict.reason, r.summary);
    log::warn("guard rejected candidate v{} after {:.1f} s ({}): {}; kept as {}.myom, v{} keeps serving", v, r.seconds,
              r.summary, r.verdict.reason, base, adapter->version());
    outcomes.push_back(fmt::format("{}: v{} rejected after {:.1f} s: {}", job_what, v, r.seconds, r.verdict.reason));
    tell_result(myoflow_msg_LOOP_REJECTED, r, r.verdict.reason);
    return;
  }
  const std::vector<std::uint8_t> bytes = model::serialize(r.candidate);
  if (bytes.size() > sizeof(msg::ModelUpdate{}.payload)) {
    ++rejected;
    log::error("candidate v{} is {} bytes; a ModelUpdate carries at most {}: not published", v, bytes.size(),
               sizeof(msg::ModelUpdate{}.payload));
    tell_result(myoflow_msg_LOOP_FAILED, r, "the candidate does not fit a ModelUpdate");
    return;
  }
  const std::string path = models.save_accepted(r.candidate, r.optimizer);
  adapter->accept(r);
  ++accepted;
  if (!job_first && job_session == session.id) adapted_serves = true;
  const bool subscribed = has_subscribers();
  if (!publish(bytes, v)) {
    log::error("no shared-memory chunk for ModelUpdate v{}; it is saved as {} and loads on the next start", v, path);
    tell_result(myoflow_msg_LOOP_FAILED, r, "accepted, but no shared-memory chunk to publish it: it loads on the next start");
    return;
  }
  tell_result(myoflow_msg_LOOP_PUBLISHED, r, r.verdict.reason);
  const double since = static_cast<double>(now_ns() - session_start_ns) / 1e9;
  log::info("published model v{} ({} bytes) after {:.1f} s, {:.1f} s after session {}'s first window ({}): {}{}", v,
            bytes.size(), r.seconds, since, job_session, r.summary, r.verdict.reason,
            subscribed ? "" : " -- no subscriber now: it loads on the next start");
  outcomes.push_back(fmt::format("{}: v{} published after {:.1f} s ({:.1f} s into the session): {}{}", job_what, v,
                                 r.seconds, since, r.verdict.reason,
                                 subscribed ? "" : " (no subscriber: it serves from the next start)"));
}

void OnlineLoop::State::new_session(std::uint32_t sid) {
  if (cfg.policy.kind == Policy::Kind::session) {
    // The old policy, kept to measure against: adapt on the day that ended, in the background
    // while the next one streams (it then serves a donning it never saw).
    if (adapter->busy()) finish_job();
    start_job("end of session", OnlineJob::Kind::adaptation);
  } else if (adapter->busy()) {
    // What it adapts is for the session that ended: it must not serve the new one.
    adapter->abort();
    finish_job();
  }
  const std::string done = fmt::format("{}/session-{}.log", cfg.store_dir, session.id);
  log::info("new session {} (was {}): the store of the last one is kept as {}; serving v{} until the first response",
            sid, session.id, done, adapter->version());
  try {
    if (store) store->rotate(done);
  } catch (const Error& e) {
    log::error("{}", e.what());
  }
  pending_replay.push_back(session.pseudo_labelled(classes.size()));
  const std::uint32_t was = session.id;
  session.clear();
  // The model adapted on the donning that ended is one a first response may try (previous_model).
  if (adapted_serves)
    adapter->keep_previous();
  else
    adapter->forget_previous();
  adapted_serves = false;
  if (cfg.reset_on_session && !adapter->serves_calibration()) {
    // A model adapted to the last donning serves this one worst of all (docs/selfcal.md).
    const model::ModelFile& m = adapter->serve_calibration();
    const auto bytes = model::serialize(m);
    const std::string path = models.save_accepted(m, model::AdamState{});
    const bool sent = bytes.size() <= sizeof(msg::ModelUpdate{}.payload) && publish(bytes, m.meta.model_version);
    log::info("new session: the calibration model serves again as v{} ({}) until the first response", m.meta.model_version,
              sent ? "published" : "saved as " + path + ", not sent");
    outcomes.push_back(fmt::format("session {}: new session: the calibration model serves again as v{}", sid,
                                   m.meta.model_version));
  }
  msg::LoopEvent e = event(myoflow_msg_LOOP_SESSION, adapter->version(), fmt::format("new session {} (was {})", sid, was));
  e.hdr.session_id = sid;
  e.session_s = 0;
  tell(e);
  if (tracker->donning() == 0) numbering.restart();  // a new session id numbers its windows afresh
}

OnlineLoop::OnlineLoop(OnlineLoopConfig cfg, Publish publish, std::function<bool()> has_subscribers)
    : s_(std::make_unique<State>(std::move(cfg), std::move(publish), std::move(has_subscribers))) {
  State& s = *s_;
  const OnlineLoopConfig& c = s.cfg;
  // The calibration model (model_file) is where every adaptation starts; the model in service is
  // the newest accepted one in the store, else the calibration model.
  s.calibration = model::load(c.model_file, c.trust);
  const model::ModelFile& calibration = s.calibration;
  model::ModelFile served = calibration;
  std::uint64_t stored_version = calibration.meta.model_version;
  if (const std::string newer = s.models.newest(stored_version); !newer.empty()) {
    log::info("serving the accepted model {} (v{}) of the store; adaptations start from {} (v{})", newer, stored_version,
              c.model_file, calibration.meta.model_version);
    served = model::load(newer, c.trust);
    if (served.meta.feature_set != calibration.meta.feature_set || served.meta.class_names != calibration.meta.class_names)
      throw Error(Exit::data, "{} and the stored model {} differ in feature set or classes", c.model_file, newer);
  }
  if (calibration.meta.architecture == "lda")
    throw Error(Exit::usage, "{} is an LDA; adaptation trains networks", c.model_file);
  s.classes = class_ids(calibration.meta);
  const std::string set = calibration.meta.feature_set;
  s.set_id = msg::feature_set_id(set);
  s.hop_s = calibration.meta.hop_ms > 0 ? calibration.meta.hop_ms / 1e3 : 0.05;
  const double hop_s = s.hop_s;
  s.input_size = model::network_from_model_file(calibration)->input_size();
  Dataset source = load_source(c.source_dir, set, s.classes);
  if (source.example_size != s.input_size)
    throw Error(Exit::data, "{}: windows of {} values, the model reads {}", c.source_dir, source.example_size, s.input_size);
  const auto split = model::split_indices(source.size(), c.guard_val_fraction, c.online.seed);
  log::info("source {}: {} labelled windows ({} for adaptation, {} held out for the guard), {} classes", c.source_dir,
            source.size(), split.train.size(), split.validation.size(), s.classes.size());

  // The label-free detector of a new donning, calibrated on the calibration session's windows.
  std::optional<SessionDetector> detector;
  if (c.detect != Detect::never) {
    SessionDetectorConfig dc;
    dc.hop_s = hop_s;
    try {
      detector.emplace(dc, calibrate(dc, source.x, source.example_size));
      log::info("session detector: a new donning is declared when the input statistics shift by {:.3g} (1.8 x the "
                "calibration session's largest), {} s of windows against the {} s before them",
                detector->threshold(), dc.test_s, dc.reference_s);
    } catch (const Error& e) {
      log::warn("session detector off: {}", e.what());
    }
  }

  OnlineConfig oc = c.online;
  oc.method = std::string(find_method(oc.method).name);
  oc.hop_s = hop_s;
  if (oc.method == "scadann" || oc.method == "scadann-reference")
    oc.heuristic = relabel::stability_config_from_seconds(c.window_s, c.max_unstable_s, c.look_back_s, hop_s, c.threshold, true);
  // The guard's stability measure: the same lengths without look-back (it counts kept windows).
  oc.evidence = relabel::stability_config_from_seconds(c.window_s, c.max_unstable_s, c.look_back_s, hop_s, c.threshold, false);
  {
    // One cycle of the calibration session through its gestures: the data in which a user has
    // shown each gesture once, and so the weight of the calibration's batch-norm statistics
    // against a new session's (online_adapter.hpp).
    const auto holds = calibration_holds(source.y, source.recording);
    s.first_plan.hold = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(holds.hold)));
    s.first_plan.cycle = s.first_plan.hold * s.classes.size();
    oc.prior_windows = c.bn_shrinkage ? holds.hold * static_cast<double>(s.classes.size()) : 0.0;
    log::info("batch-norm statistics of a session of n windows: n / (n + {:.0f}) of the way from the calibration's "
              "({} classes x a median hold of {:.1f} s in the calibration session)",
              oc.prior_windows, s.classes.size(), holds.hold * hop_s);
  }
  oc.calibration_labels = source.y;
  oc.window_s = calibration.meta.window_ms > 0 ? calibration.meta.window_ms / 1e3 : hop_s;
  if (oc.method.starts_with("scadann-bn") || oc.method.starts_with("scadann-cal")) {
    // The heuristic's lengths from the calibration session and its model (heuristic_rule.hpp),
    // found once here rather than by every job (each starts from the same calibration model).
    CalibrationHolds h;
    auto net = model::network_from_model_file(calibration);
    oc.heuristic = heuristic_from_calibration(source, *net, hop_s, oc.window_s, {}, &h);
    log::info("{}: calibration holds of {:.1f} s (median of {} runs), predictions trailing by {:.2f} s: window {} "
              "segments, longest kept instability {}, look-back {}", oc.method, h.hold * hop_s, h.runs, h.lag * hop_s,
              oc.heuristic->window, oc.heuristic->max_unstable,
              oc.heuristic->look_back ? fmt::format("{} segments", oc.heuristic->look_back_segments) : std::string("off"));
  }
  s.cfg.online = oc;
  s.adapter = std::make_unique<OnlineAdapter>(oc, calibration, c.model_file, served, select(source, split.train),
                                              select(source, split.validation));
  source = Dataset{};
  log::info("guard: the calibration model {} (v{}) scores {:.2f} % on the held-out source; no candidate more than {:.2f} "
            "points below it or below the served model is published",
            c.model_file, calibration.meta.model_version, 100 * s.adapter->start_accuracy(), 100 * oc.guard.max_drop);

  if (c.first_response_s && !(*c.first_response_s >= 0))
    throw Error(Exit::usage, "first_response_s={} must be hold, 0 (none) or a number of seconds", *c.first_response_s);
  // By default the first response waits for the session's first whole gesture: fewer windows
  // hold part of one, more leave a new donning served by the calibration's statistics for longer.
  s.first_plan.first = c.first_response_s ? static_cast<std::uint64_t>(std::llround(*c.first_response_s / hop_s))
                                          : s.first_plan.hold;
  s.first_plan.again = c.first_again;
  s.trigger_file = c.store_dir + "/adapt.now";
  if (!(c.hold_out >= 0 && c.hold_out < 1)) throw Error(Exit::usage, "hold_out={} must lie in [0, 1)", c.hold_out);
  if (c.fault != "none" && c.fault != "bad_model" && c.fault != "bad_first")
    throw Error(Exit::usage, "fault={} is not one of none, bad_model, bad_first", c.fault);
  const std::string again = c.first_again == FirstResponses::Again::hold
                                ? fmt::format("after each {:.1f} s until {:.1f} s, then each time the session has doubled",
                                              static_cast<double>(s.first_plan.hold) * hop_s,
                                              static_cast<double>(s.first_plan.cycle) * hop_s)
                                : std::string("each time the session has doubled");
  log::info("policy {}; first response at {:.1f} s of a new session's data{}, again {} until an adapted model serves; "
            "newest {:.0f} % of the session held out for the guard",
            c.policy.describe(), static_cast<double>(s.first_plan.first) * hop_s,
            c.first_response_s ? "" : " (one median hold of the calibration session)", again, 100 * c.hold_out);

  // The session store: replay what an earlier run of this stage kept.
  s.session = OnlineSession(s.input_size);
  auto on_record = [&s](std::uint8_t type, std::span<const std::uint8_t> b) { s.session.apply(type, b); };
  const std::string log_path = c.store_dir + "/session.log";
  try {
    s.store.emplace(log_path, on_record, c.store_max_bytes);
  } catch (const Error& e) {
    if (e.code() != Exit::data) throw;
    // A record that parses but does not fit this model: keep the file aside and start over.
    const std::string aside = log_path + ".unusable-" + std::to_string(now_ns());
    fs::rename(log_path, aside);
    log::error("session store does not fit this model ({}); moved to {}", e.what(), aside);
    s.session.clear();
    s.store.emplace(log_path, on_record, c.store_max_bytes);
  }
  {
    const auto& rep = s.store->report();
    log::info("session store {}: {} records ({} windows, {} predictions, {} spans, {} adaptations){}{}",
              s.store->path(), rep.records, s.session.windows.size(), s.session.predictions, s.session.spans.size(),
              s.session.adaptations, rep.created ? ", new" : ", resumed",
              rep.quarantined ? fmt::format("; corrupted file quarantined as {}: {}", rep.quarantine_path, rep.reason)
              : rep.truncated ? fmt::format("; torn tail cut ({} bytes): {}", rep.truncated_bytes, rep.reason)
                              : std::string());
  }
  // Earlier sessions (rotated store files): their pseudo-labelled windows join the replay side.
  std::vector<std::string> skipped;
  for (auto& old : earlier_sessions(c.store_dir, s.input_size, s.classes.size(), &skipped)) {
    log::info("earlier session {} ({}): {} windows, {} pseudo-labelled join the replay side", old.id, old.path,
              old.windows, old.pseudo_labelled.size());
    s.adapter->add_replay(std::move(old.pseudo_labelled));
  }
  for (const auto& why : skipped) log::warn("earlier session not used: {}", why);
  // Resumed: the stored session's id says which donning of which header session it is.
  s.tracker.emplace(std::move(detector), c.detect, s.session.id);
  // Resumed while a model adapted on this session serves: no first response replaces it, and at
  // the next session it is the last session's model a first response may try (previous_model).
  const std::string* kind = served.meta.find_extra("online_kind");
  const std::string* of = served.meta.find_extra("online_session");
  if (kind && of && *kind == "adaptation" && *of == std::to_string(s.session.id) && !s.session.windows.empty()) {
    s.adapted_serves = true;
    log::info("the served v{} was adapted on session {}, which resumes: it keeps serving it", served.meta.model_version,
              s.session.id);
  }
  s.next_sync = now_ns() + 1'000'000'000;
  s.session_start_ns = now_ns();
}

OnlineLoop::~OnlineLoop() = default;  // the adapter stops and joins its worker

OnlineLoop::Input OnlineLoop::window(const msg::FeatureFrame& f) {
  State& s = *s_;
  if (f.n_values == 0) return Input::ignored;
  if (f.feature_set != s.set_id || f.n_values != s.input_size) {
    ++s.other_sets;
    return Input::ignored;
  }
  if (!finite_window(f.values, f.n_values)) {  // never stored, never trained on
    if (s.bad_windows++ == 0)
      log::error("window {}: a NaN or infinite feature value; refused (not stored, not trained on), and counted from here",
                 f.window_index);
    return Input::refused;
  }
  // The session this window belongs to: the header's, or a new donning the detector saw.
  const auto step = s.tracker->push(f.hdr.session_id, {f.values, f.n_values}, s.session.known);
  if (step.change)
    log::info("session detector: a new donning at window {} (shift {:.3g}, threshold {:.3g}); it starts session {}",
              f.window_index, step.change->score, step.change->threshold, step.session);
  if (s.session.known && step.session != s.session.id) s.new_session(step.session);
  if (!s.session.known) {
    s.session.known = true;
    s.session.id = step.session;
    s.session_start_ns = now_ns();
    s.put(record_session, session_record(s.session.id));
  }
  const std::uint64_t wi = s.numbering.stored(f.window_index, s.session, true);
  s.put(record_window, window_record(wi, step.session, static_cast<std::int32_t>(f.hdr.recording_id), f.values, f.n_values));
  s.session.add_window(wi, static_cast<std::int32_t>(f.hdr.recording_id), f.values, f.n_values);
  return Input::taken;
}

void OnlineLoop::prediction(const msg::Prediction& p) {
  State& s = *s_;
  if (p.n_classes == 0) return;
  if (const std::uint32_t nt = std::min(p.hdr.n_trace, msg::max_trace); nt > 0) {
    const int busy = s.adapter->busy() && !s.adapter->done() ? 1 : 0;
    const auto& last_entry = p.hdr.trace[nt - 1];
    if (last_entry.t_out_ns > 0) {
      s.e2e[busy].record(last_entry.t_out_ns - p.hdr.trace[0].t_in_ns);
      s.infer_compute[busy].record(last_entry.t_out_ns - last_entry.t_in_ns);
    }
  }
  s.put(record_prediction, prediction_record(s.numbering.stored(p.window_index, s.session), p.model_version, p.gesture,
                                             p.probabilities, std::min(p.n_classes, msg::max_classes)));
  ++s.session.predictions;
}

OnlineLoop::Input OnlineLoop::span(const msg::LabelSpan& l) {
  State& s = *s_;
  if (const std::string why = span_problem(l.first_window, l.last_window, l.gesture, l.kind, s.classes.size());
      !why.empty()) {
    if (s.bad_spans++ == 0) log::error("{}; refused (not stored, labels nothing), and counted from here", why);
    return Input::refused;
  }
  const std::uint64_t first = s.numbering.stored(l.first_window, s.session), last = s.numbering.stored(l.last_window, s.session);
  s.put(record_span, span_record(first, last, l.gesture, l.kind, l.model_version));
  s.session.spans.push_back({first, last, l.gesture, l.kind});
  return Input::taken;
}

void OnlineLoop::on_event(Notify notify) { s_->notify = std::move(notify); }

void OnlineLoop::step() {
  State& s = *s_;
  if (s.store && now_ns() >= s.next_sync) {
    s.store->sync();
    s.next_sync = now_ns() + 1'000'000'000;
  }
  if (s.adapter->busy() && s.adapter->done()) s.finish_job();
  const std::uint64_t rows = s.session.windows.size();
  // The first response's statistics come from the few gestures of the first seconds; until an
  // adapted model serves, they are estimated again as the session shows more of them.
  if (s.first_plan.first > 0 && !s.adapted_serves && rows >= s.first_plan.next_due(s.session.first_response_at) &&
      !s.adapter->busy()) {
    s.start_job(s.session.first_response_at == 0 ? "first response" : "first response again",
                OnlineJob::Kind::first_response);
  } else if (s.cfg.policy.due(rows, s.session.adapted_at, s.hop_s) && (s.first_plan.first == 0 || s.session.first_response_at > 0)) {
    s.start_job("every", OnlineJob::Kind::adaptation);
  }
  // adapt.now is the operator's request (the command policy's only trigger; an extra one under
  // the others): the web monitor's "adapt now" writes it.
  if (fs::exists(s.trigger_file)) {
    std::error_code ec;
    fs::remove(s.trigger_file, ec);
    if (!s.start_job("command", OnlineJob::Kind::adaptation))
      log::warn("adapt.now: an adaptation is running or too few windows; ignored");
  }
}

void OnlineLoop::end_of_stream(const std::function<bool()>& wait) {
  State& s = *s_;
  auto await = [&] {
    bool running = true;
    while (!s.adapter->done() && (running = wait())) {
    }
    if (!running) s.adapter->abort();
    s.finish_job();
    return running;
  };
  bool running = true;
  if (s.adapter->busy()) {
    log::info("end of stream: waiting for the running adaptation");
    running = await();
  }
  const auto kind = s.cfg.policy.kind;
  if ((kind == Policy::Kind::end || kind == Policy::Kind::session) && running) {
    if (s.start_job("end of stream", OnlineJob::Kind::adaptation))
      await();
    else
      log::info("end of stream: {} session windows, fewer than min_windows={}: no adaptation", s.session.windows.size(),
                s.cfg.min_windows);
  }
}

void OnlineLoop::close() {
  State& s = *s_;
  if (s.adapter->busy()) {
    s.adapter->abort();
    s.finish_job();
  }
  if (s.store) s.store->sync();
  log::info("live-path latency (ingest in -> infer out) without an adaptation running: p50 {:.1f} us p99 {:.1f} us "
            "max {:.1f} us over {} windows; with one running: p50 {:.1f} us p99 {:.1f} us max {:.1f} us over {} windows",
            micros(s.e2e[0], 0.5), micros(s.e2e[0], 0.99), micros(s.e2e[0], 1.0), s.e2e[0].count(), micros(s.e2e[1], 0.5),
            micros(s.e2e[1], 0.99), micros(s.e2e[1], 1.0), s.e2e[1].count());
  log::info("infer compute without an adaptation running: p50 {:.1f} us p99 {:.1f} us over {} windows; with one "
            "running: p50 {:.1f} us p99 {:.1f} us over {} windows",
            micros(s.infer_compute[0], 0.5), micros(s.infer_compute[0], 0.99), s.infer_compute[0].count(),
            micros(s.infer_compute[1], 0.5), micros(s.infer_compute[1], 0.99), s.infer_compute[1].count());
  log::info("end: {} windows, {} predictions, {} spans in the session ({} store failures, {} frames of other sets, {} "
            "windows and {} spans refused); {} adaptations: {} accepted, {} rejected by the guard, {} failed; serving v{}",
            s.session.windows.size(), s.session.predictions, s.session.spans.size(), s.store_failures, s.other_sets,
            s.bad_windows, s.bad_spans, s.jobs, s.accepted, s.rejected, s.failed, s.adapter->version());
}

void OnlineLoop::print_summary(std::string_view node_name) const {
  const State& s = *s_;
  fmt::print("{}: {} adaptations ({} published, {} rejected by the guard, {} failed), serving v{}\n", node_name, s.jobs,
             s.accepted, s.rejected, s.failed, s.adapter->version());
  for (const auto& o : s.outcomes) fmt::print("  {}\n", o);
  fmt::print("  live path (ingest in -> infer out) p50/p99: {:.1f}/{:.1f} us over {} windows with no adaptation running, "
             "{:.1f}/{:.1f} us over {} with one\n",
             micros(s.e2e[0], 0.5), micros(s.e2e[0], 0.99), s.e2e[0].count(), micros(s.e2e[1], 0.5), micros(s.e2e[1], 0.99),
             s.e2e[1].count());
  std::fflush(stdout);
}

}  // namespace myoflow::adapt
