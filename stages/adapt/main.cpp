// myoflow-adapt: the background self-calibration of the online loop (DESIGN sections 1 and 6).
//
//   myoflow-adapt source=<extract folder> model_file=<model.myom> store=<dir> policy=every:30 method=scadann
//
// Takes the session's unlabelled windows (`features`), the served predictions (`predictions`)
// and the online pseudo-labels (`labels`, LabelSpans from myoflow-relabel); keeps them in an
// append-only session store (<store>/session.log: every record with length and CRC-32, a restart
// replays it, a torn last record is cut, a corrupted file is quarantined); and, by policy
// (end: at the end of the stream; every:<s>: every <s> seconds of new data; command: when the
// file <store>/adapt.now appears), adapts the model in service on a worker thread at a lower CPU
// priority (nice), so the stage keeps consuming. The candidate must pass the guard (guard.hpp:
// source validation accuracy against the served model and against the starting model of
// model_file, pseudo-label agreement); a rejected one is kept in
// <store>/rejected/ with its reason, an accepted one is saved as <store>/models/v<N>.myom (+ .adam)
// and published on `model` as a ModelUpdate with the next version, for infer to swap in.
// A restart resumes from the store and from the newest accepted model in <store>/models/.

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "myoflow/adapt/extracted.hpp"
#include "myoflow/adapt/guard.hpp"
#include "myoflow/adapt/live_input.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/adapt/store.hpp"
#include "myoflow/features/feature_set.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/model_file.hpp"
#include "myoflow/model/schedule.hpp"
#include "myoflow/relabel/stability.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/latency_histogram.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;
namespace fs = std::filesystem;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("features", "features", "input topic of FeatureFrames (the session's windows)", "in", "FeatureFrame");
  auto pr = port_params("predictions", "predictions", "input topic of the served Predictions", "in", "Prediction");
  auto lb = port_params("labels", "labels", "input topic of LabelSpans (online pseudo-labels)", "in", "LabelSpan");
  auto out = port_params("model", "model", "output topic of accepted ModelUpdates", "out", "ModelUpdate");
  for (auto* v : {&pr, &lb, &out}) s.insert(s.end(), v->begin(), v->end());
  s.insert(s.end(), {
      {"source", "", "labelled source data: a folder written by myoflow extract (<set>.npy, labels.npy, windows.npy)", true},
      {"model_file", "", "the model in service at the start (its optimiser state <model>.adam is used if there)", true},
      {"allow_untrusted_model", "false",
       "load model_file and the store's models even where another user could have written them (docs/reliability.md)"},
      {"store", "adapt-store", "directory of the session store, accepted models (models/) and rejected ones (rejected/)"},
      {"store_max_bytes", "0", "quota of the session store file; 0 = none (a full disk is reported the same way)"},
      {"method", "scadann", "adaptation: scadann, dann, mv, adabn"},
      {"policy", "end", "end (at end of stream), session (at the end of each session and of the stream), "
                        "every:<seconds of new data>, or command (<store>/adapt.now appears)"},
      {"min_windows", "100", "fewest session windows to adapt on"},
      {"max_epochs", "0", "epochs per training phase; 0 = the method's default"},
      {"patience", "0", "early-stopping patience; 0 = the method's default"},
      {"seed", "1", "seed of the adaptation and of the source validation split"},
      {"nice", "10", "nice increment of the training thread (lower CPU priority than the live path)"},
      {"guard_max_drop", "0.05", "source validation accuracy may drop by at most this (absolute) below the served model "
                                 "and below the starting model (model_file)"},
      {"guard_start_bound", "true", "also bound the drop against the starting model (false: only against the served one)"},
      {"guard_min_agreement", "0.5", "the candidate must agree with at least this share of the kept pseudo-labels"},
      {"guard_min_class_ratio", "0.5", "it must predict at least this share of the classes the current model predicts"},
      {"guard_val_fraction", "0.1", "share of the source held out (never trained on) for the guard"},
      {"threshold", "0.65", "scadann: stability threshold of its own relabelling (0.85 for 7 classes)"},
      {"window_s", "1.5", "scadann: stability window of its own relabelling"},
      {"max_unstable_s", "2", "scadann: longest instability its relabelling keeps"},
      {"look_back_s", "0.5", "scadann: look-back of its relabelling"},
      {"end_wait_s", "5", "after the features' end of stream, wait this long for the other inputs' ends"},
      {"fault", "none", "test hook: none, bad_model (every candidate is broken), bad_first (the session's first one is)"},
  });
  return s;
}

enum Rec : std::uint8_t { rec_feature = 1, rec_prediction = 2, rec_span = 3, rec_adaptation = 4, rec_session = 5 };

// The labelled windows of a folder written by `myoflow extract`, as class indices of `classes`.
adapt::Dataset load_source(const std::string& dir, const std::string& set, const std::vector<std::int32_t>& classes) {
  adapt::Extracted e = adapt::read_extracted(dir, set);
  adapt::Dataset d = adapt::kept(e.data, adapt::class_indices(e.data.y, classes));
  if (d.size() == 0) throw Error(Exit::data, "{}: no window has a label that is one of the model's classes", dir);
  adapt::check(d, classes.size(), dir.c_str());
  return d;
}

// The session: what the store holds, in memory.
struct Session {
  bool known = false;
  std::uint32_t id = 0;
  adapt::Examples target;
  std::vector<std::uint64_t> windows;           // window_index per target row
  std::map<std::uint64_t, std::size_t> row_of;  // window_index -> row
  struct Span {
    std::uint64_t first, last;
    std::int32_t gesture;
    std::uint32_t kind;
  };
  std::vector<Span> spans;
  std::uint64_t predictions = 0;
  std::uint64_t adapted_at = 0;  // rows at the last adaptation
  std::uint64_t adaptations = 0;

  void clear() { *this = Session{}; }
  void add_window(std::uint64_t w, std::int32_t recording, const float* v, std::size_t n) {
    if (row_of.contains(w)) return;  // a replayed duplicate
    row_of[w] = windows.size();
    windows.push_back(w);
    target.recording.push_back(recording);
    target.x.insert(target.x.end(), v, v + n);
  }
  // Class index per row from the spans applied in order (-1 = none or dropped).
  std::vector<std::int32_t> pseudo() const {
    std::vector<std::int32_t> out(windows.size(), -1);
    for (const auto& s : spans)
      for (auto it = row_of.lower_bound(s.first); it != row_of.end() && it->first <= s.last; ++it)
        out[it->second] = s.kind == 2 ? -1 : s.gesture;
    return out;
  }
};

struct Job {
  adapt::Examples target;
  std::vector<std::int32_t> pseudo;
  std::uint64_t version = 0;  // of the candidate
  std::uint64_t rows = 0;
  bool sabotage = false;
};
struct JobResult {
  bool failed = false;
  std::string error;
  adapt::GuardVerdict verdict;
  model::ModelFile candidate;
  model::AdamState optimizer;
  double seconds = 0;
  std::string summary;
};

class Adapter {
 public:
  // start_accuracy: the starting (calibration) model's accuracy on source_val; < 0 = not bounded.
  Adapter(const Params& p, model::ModelFile current, std::string current_path, adapt::Dataset source_train,
          adapt::Dataset source_val, double hop_s, double start_accuracy)
      : p_(p), hop_s_(hop_s), start_accuracy_(start_accuracy), current_(std::move(current)),
        current_path_(std::move(current_path)), source_train_(std::move(source_train)), source_val_(std::move(source_val)) {
    guard_.max_drop = p.real("guard_max_drop");
    guard_.min_agreement = p.real("guard_min_agreement");
    guard_.min_class_ratio = p.real("guard_min_class_ratio");
    adapt::check(guard_);
    relabel::stability_config_from_seconds(p.real("window_s"), p.real("max_unstable_s"), p.real("look_back_s"), hop_s,
                                           p.real("threshold"), true);  // refuse bad lengths now
    method_ = p.str("method");
    if (method_ != "scadann" && method_ != "dann" && method_ != "mv" && method_ != "adabn")
      throw Error(Exit::usage, "method={} is not one of scadann, dann, mv, adabn", method_);
  }
  ~Adapter() {
    abort_ = true;
    if (thread_.joinable()) thread_.join();
  }
  bool busy() const { return thread_.joinable(); }
  bool done() const { return done_.load(); }
  const model::ModelFile& current() const { return current_; }
  std::uint64_t version() const { return current_.meta.model_version; }

  void start(Job job) {
    done_ = false;
    thread_ = std::thread([this, j = std::move(job)]() mutable { work(std::move(j)); });
  }
  JobResult collect() {
    thread_.join();
    done_ = false;
    return std::move(result_);
  }
  void accept(const JobResult& r, const std::string& path) {
    current_ = r.candidate;
    current_path_ = path;
  }
  void abort() { abort_ = true; }
  /// An earlier session's pseudo-labelled windows; only while no job runs.
  void add_replay(adapt::Dataset d) {
    if (d.size() > 0) replay_.push_back(std::move(d));
  }
  std::size_t replay_windows() const {
    std::size_t n = 0;
    for (const auto& d : replay_) n += d.size();
    return n;
  }

 private:
  struct Aborted {};
  void work(Job job) {
    if (setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), static_cast<int>(p_.integer("nice"))) != 0)
      log::warn("adaptation thread: setpriority failed: {}", std::strerror(errno));
    JobResult r;
    const std::int64_t t0 = now_ns();
    try {
      auto net = model::network_from_model_file(current_);
      auto fit = [&](adapt::FitConfig f, std::shared_ptr<const model::AdamState> resume) {
        if (p_.integer("max_epochs") > 0) f.max_epochs = static_cast<int>(p_.integer("max_epochs"));
        if (p_.integer("patience") > 0) f.patience = static_cast<int>(p_.integer("patience"));
        f.seed = static_cast<std::uint64_t>(p_.integer("seed"));
        f.resume = std::move(resume);
        const std::uint64_t v = job.version;
        f.progress = [this, v](const adapt::Progress& pr) {
          if (abort_) throw Aborted{};
          log::info("adapting v{}: {} epoch {}/{} train {:.4f} val {:.4f} lr {:.2e} {:.1f} s", v, pr.phase, pr.epoch + 1,
                    pr.max_epochs, pr.train_loss, pr.val_loss, pr.lr, pr.elapsed_s);
        };
        return f;
      };
      const auto resume = adapt::load_optimizer(current_path_);
      if (method_ == "scadann") {
        adapt::ScadannConfig c;
        c.dann.fit = fit(c.dann.fit, resume);
        c.fit = fit(c.fit, nullptr);
        c.heuristic = relabel::stability_config_from_seconds(p_.real("window_s"), p_.real("max_unstable_s"),
                                                             p_.real("look_back_s"), hop_s_, p_.real("threshold"), true);
        const auto res = adapt::scadann(*net, source_train_, job.target, replay_, c);
        r.optimizer = res.step3.best_epoch >= 0 ? res.step3.optimizer : res.dann.optimizer;
        r.summary = fmt::format("dann {} epochs; {} of {} windows pseudo-labelled; step 3 {} epochs", res.dann.epochs,
                                res.pseudo_labelled.size(), job.target.size(), res.step3.epochs);
      } else if (method_ == "dann") {
        adapt::DannConfig c;
        c.fit = fit(c.fit, resume);
        const auto res = adapt::dann(*net, source_train_, job.target, c);
        r.optimizer = res.optimizer;
        r.summary = fmt::format("dann {} epochs", res.epochs);
      } else if (method_ == "mv") {
        adapt::MvConfig c;
        c.fit = fit(c.fit, resume);
        const auto res = adapt::mv(*net, source_train_, job.target, c);
        r.optimizer = res.optimizer;
        r.summary = fmt::format("mv {} epochs", res.epochs);
      } else {
        adapt::adabn(*net, job.target);
        r.summary = "batch-norm statistics re-estimated";
      }
      if (job.sabotage) {  // the test hook: a broken model the guard must refuse
        for (const auto& name : net->parameter_names())
          for (float& v : net->tensor_data(name)) v = 0.0f;
        net->parameters_changed();
        r.summary += "; then broken on purpose (fault hook)";
      }
      auto cur = model::network_from_model_file(current_);
      auto m = adapt::measure_guard(*cur, *net, source_val_, job.target, job.pseudo);
      m.start_source_accuracy = start_accuracy_;
      r.verdict = adapt::judge(guard_, m);
      model::ModelMeta meta = current_.meta;
      meta.model_version = job.version;
      meta.created_utc = model::utc_now_iso8601();
      meta.training_data = fmt::format("{}; adapted online by {} on {} windows of the session", current_.meta.training_data,
                                       method_, job.target.size());
      r.candidate = model::to_model_file(*net, meta);
    } catch (const Aborted&) {
      r.failed = true;
      r.error = "stopped";
    } catch (const std::exception& e) {
      r.failed = true;
      r.error = e.what();
    }
    r.seconds = static_cast<double>(now_ns() - t0) / 1e9;
    result_ = std::move(r);
    done_ = true;
  }

  const Params& p_;
  double hop_s_;
  double start_accuracy_;
  model::ModelFile current_;
  std::string current_path_;
  adapt::Dataset source_train_, source_val_;
  std::vector<adapt::Dataset> replay_;
  adapt::GuardConfig guard_;
  std::string method_;
  std::thread thread_;
  std::atomic<bool> done_{false}, abort_{false};
  JobResult result_;
};

// The newest v<N>.myom in dir, or "".
std::string newest_model(const std::string& dir, std::uint64_t& version) {
  std::string best;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return best;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    if (f.size() < 7 || f[0] != 'v' || !f.ends_with(".myom")) continue;
    std::uint64_t v = 0;
    const auto [p, err] = std::from_chars(f.data() + 1, f.data() + f.size() - 5, v);
    if (err != std::errc() || p != f.data() + f.size() - 5) continue;
    if (v > version) {
      version = v;
      best = e.path().string();
    }
  }
  return best;
}

// Rebuilds the session from one store record. Throws Error(data) for a record that does not fit.
void apply_record(Session& session, std::uint8_t type, std::span<const std::uint8_t> b, std::size_t input_size) {
  adapt::RecordReader r(b);
  switch (type) {
    case rec_session:
      session.known = true;
      session.id = r.get<std::uint32_t>();
      break;
    case rec_feature: {
      const auto w = r.get<std::uint64_t>();
      r.get<std::uint32_t>();
      const auto rec = r.get<std::int32_t>();
      const auto n = r.get<std::uint32_t>();
      if (n != input_size) throw Error(Exit::data, "a stored window of {} values (the model reads {})", n, input_size);
      std::vector<float> v(n);
      r.get_floats(v.data(), n);
      session.add_window(w, rec, v.data(), n);
      break;
    }
    case rec_prediction:
      ++session.predictions;
      break;
    case rec_span: {
      Session::Span sp{};
      sp.first = r.get<std::uint64_t>();
      sp.last = r.get<std::uint64_t>();
      sp.gesture = r.get<std::int32_t>();
      sp.kind = r.get<std::uint32_t>();
      session.spans.push_back(sp);
      break;
    }
    case rec_adaptation:
      session.adapted_at = r.get<std::uint64_t>();
      ++session.adaptations;
      break;
    default:
      break;
  }
}

// An earlier session's windows with the pseudo-labels it was given online (dropped ones left out):
// the replay side of SCADANN's step 3.
adapt::Dataset pseudo_labelled(const Session& s, std::size_t classes) {
  const auto labels = s.pseudo();
  adapt::Dataset d;
  d.example_size = s.target.example_size;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] < 0 || static_cast<std::size_t>(labels[i]) >= classes) continue;
    d.x.insert(d.x.end(), s.target.example(i), s.target.example(i) + d.example_size);
    d.y.push_back(labels[i]);
    d.recording.push_back(s.target.recording[i]);
  }
  return d;
}

void run(Node& node) {
  const Params& p = node.params();
  const std::string store_dir = p.str("store");
  fs::create_directories(store_dir + "/models");
  fs::create_directories(store_dir + "/rejected");

  // The model in service: the newest accepted one in the store, else model=.
  const model::Trust trust = p.flag("allow_untrusted_model") ? model::Trust::any : model::Trust::checked;
  std::string model_path = p.str("model_file");
  model::ModelFile start = model::load(model_path, trust);
  const model::ModelFile calibration = start;  // the guard's fixed reference (drift across swaps and restarts)
  std::uint64_t stored_version = start.meta.model_version;
  if (const std::string newer = newest_model(store_dir + "/models", stored_version); !newer.empty()) {
    log::info("resuming from the accepted model {} (v{}) instead of {} (v{})", newer, stored_version, model_path,
              start.meta.model_version);
    model_path = newer;
    start = model::load(model_path, trust);
  }
  if (start.meta.architecture == "lda") throw Error(Exit::usage, "{} is an LDA; adaptation trains networks", model_path);
  const std::vector<std::int32_t> classes = adapt::class_ids(start.meta);
  const std::string set = start.meta.feature_set;
  const std::uint32_t set_id = features::feature_set_id(set);
  const double hop_s = start.meta.hop_ms > 0 ? start.meta.hop_ms / 1e3 : 0.05;
  std::size_t input_size = 0;
  {
    auto net = model::network_from_model_file(start);
    input_size = net->input_size();
  }
  adapt::Dataset source = load_source(p.str("source"), set, classes);
  if (source.example_size != input_size)
    throw Error(Exit::data, "{}: windows of {} values, the model reads {}", p.str("source"), source.example_size, input_size);
  const auto split = model::split_indices(source.size(), p.real("guard_val_fraction"), static_cast<std::uint64_t>(p.integer("seed")));
  log::info("source {}: {} labelled windows ({} for adaptation, {} held out for the guard), {} classes",
            p.str("source"), source.size(), split.train.size(), split.validation.size(), classes.size());
  adapt::Dataset source_val = adapt::select(source, split.validation);
  double start_accuracy = -1;
  if (p.flag("guard_start_bound")) {
    if (calibration.meta.feature_set != set || calibration.meta.class_names != start.meta.class_names)
      throw Error(Exit::data, "{} and the stored model {} differ in feature set or classes", p.str("model_file"), model_path);
    auto net = model::network_from_model_file(calibration);
    if (net->input_size() != input_size)
      throw Error(Exit::data, "{} reads {} values, the stored model {} reads {}", p.str("model_file"), net->input_size(),
                  model_path, input_size);
    start_accuracy = adapt::source_accuracy(*net, source_val);
    log::info("guard: the starting model {} (v{}) scores {:.2f} % on the held-out source; no candidate more than {:.2f} "
              "points below it or below the served model is published",
              p.str("model_file"), calibration.meta.model_version, 100 * start_accuracy, 100 * p.real("guard_max_drop"));
  }
  Adapter adapter(p, start, model_path, adapt::select(source, split.train), std::move(source_val), hop_s,
                  start_accuracy);
  source = adapt::Dataset{};

  // Policy.
  const std::string policy = p.str("policy");
  double every_s = 0;
  if (policy.rfind("every:", 0) == 0) {
    every_s = std::atof(policy.c_str() + 6);
    if (!(every_s > 0)) throw Error(Exit::usage, "policy={}: every:<seconds> needs a positive number", policy);
  } else if (policy != "end" && policy != "session" && policy != "command") {
    throw Error(Exit::usage, "policy={} is not one of end, session, every:<seconds>, command", policy);
  }
  const auto every_rows = static_cast<std::uint64_t>(std::llround(every_s / hop_s));
  const auto min_windows = static_cast<std::uint64_t>(std::max<std::int64_t>(1, p.integer("min_windows")));
  const std::string fault = p.str("fault");
  if (fault != "none" && fault != "bad_model" && fault != "bad_first")
    throw Error(Exit::usage, "fault={} is not one of none, bad_model, bad_first", fault);
  const std::string trigger_file = store_dir + "/adapt.now";

  // The session store: replay what an earlier run of this stage kept.
  Session session;
  auto on_record = [&](std::uint8_t type, std::span<const std::uint8_t> b) { apply_record(session, type, b, input_size); };
  session.target.example_size = input_size;
  std::optional<adapt::SessionStore> store;
  try {
    store.emplace(store_dir + "/session.log", on_record, static_cast<std::uint64_t>(p.integer("store_max_bytes")));
  } catch (const Error& e) {
    if (e.code() != Exit::data) throw;
    // A record that parses but does not fit this model: keep the file aside and start over.
    const std::string aside = store_dir + "/session.log.unusable-" + std::to_string(now_ns());
    fs::rename(store_dir + "/session.log", aside);
    log::error("session store does not fit this model ({}); moved to {}", e.what(), aside);
    session = Session{};
    session.target.example_size = input_size;
    store.emplace(store_dir + "/session.log", on_record, static_cast<std::uint64_t>(p.integer("store_max_bytes")));
  }
  {
    const auto& rep = store->report();
    log::info("session store {}: {} records ({} windows, {} predictions, {} spans, {} adaptations){}{}",
              store->path(), rep.records, session.windows.size(), session.predictions, session.spans.size(),
              session.adaptations, rep.created ? ", new" : ", resumed",
              rep.quarantined ? fmt::format("; corrupted file quarantined as {}: {}", rep.quarantine_path, rep.reason)
              : rep.truncated ? fmt::format("; torn tail cut ({} bytes): {}", rep.truncated_bytes, rep.reason)
                              : std::string());
  }

  // Earlier sessions (rotated store files): their pseudo-labelled windows join the source side.
  {
    std::vector<std::string> earlier;
    for (const auto& e : fs::directory_iterator(store_dir)) {
      const std::string f = e.path().filename().string();
      if (f.rfind("session-", 0) == 0 && f.ends_with(".log")) earlier.push_back(e.path().string());
    }
    std::sort(earlier.begin(), earlier.end());
    for (const auto& path : earlier) {
      Session old;
      old.target.example_size = input_size;
      try {
        adapt::SessionStore s(path, [&](std::uint8_t t, std::span<const std::uint8_t> b) { apply_record(old, t, b, input_size); });
      } catch (const Error& e) {
        log::warn("earlier session {} not used: {}", path, e.what());
        continue;
      }
      adapter.add_replay(pseudo_labelled(old, classes.size()));
      log::info("earlier session {} ({}): {} windows, {} pseudo-labelled join the source side", old.id, path,
                old.windows.size(), pseudo_labelled(old, classes.size()).size());
    }
  }

  auto features_in = node.subscriber<msg::FeatureFrame>("features");
  auto predictions_in = node.subscriber<msg::Prediction>("predictions");
  auto labels_in = node.subscriber<msg::LabelSpan>("labels");
  auto model_out = node.publisher<msg::ModelUpdate>("model");
  node.ready();

  std::uint64_t store_failures = 0, other_sets = 0, accepted = 0, rejected = 0, failed = 0, jobs = 0;
  std::uint64_t bad_windows = 0, bad_spans = 0;  // refused live input (live_input.hpp)
  bool store_full_logged = false;
  auto put = [&](std::uint8_t type, const adapt::RecordWriter& w) {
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
  };
  std::int64_t next_sync = now_ns() + 1'000'000'000;
  std::vector<adapt::Dataset> pending_replay;  // finished sessions, for the replay side once no job runs

  // One line per adaptation for the end-of-stream summary on stdout (the launcher's <node>.out).
  std::vector<std::string> outcomes;
  std::string job_what;  // of the running job: what triggered it, on how many windows
  auto start_job = [&](const char* why) {
    if (adapter.busy() || session.windows.size() < min_windows) return false;
    for (auto& d : pending_replay) adapter.add_replay(std::move(d));
    pending_replay.clear();
    Job job;
    job.target = session.target;
    job.pseudo = session.pseudo();
    // Class index per pseudo-label: spans carry the class index the model predicted.
    job.version = adapter.version() + 1;
    job.rows = session.windows.size();
    // bad_first: the session's first adaptation, counted in the store, so a restart does not repeat it.
    job.sabotage = fault == "bad_model" || (fault == "bad_first" && session.adaptations == 0);
    ++jobs;
    ++session.adaptations;
    session.adapted_at = job.rows;
    adapt::RecordWriter w;
    w.put<std::uint64_t>(job.rows).put<std::uint64_t>(job.version);
    put(rec_adaptation, w);
    log::info("adaptation {} ({}): {} on {} windows of session {} ({} pseudo-labelled online), {} replayed windows of "
              "earlier sessions, candidate v{}", jobs, why, p.str("method"), job.rows, session.id,
              std::count_if(job.pseudo.begin(), job.pseudo.end(), [](std::int32_t v) { return v >= 0; }),
              adapter.replay_windows(), job.version);
    job_what = fmt::format("{} on {} windows", why, job.rows);
    adapter.start(std::move(job));
    return true;
  };

  auto finish_job = [&] {
    JobResult r = adapter.collect();
    if (r.failed) {
      ++failed;
      log::error("adaptation failed after {:.1f} s: {}; v{} keeps serving", r.seconds, r.error, adapter.version());
      outcomes.push_back(fmt::format("{}: failed after {:.1f} s: {}", job_what, r.seconds, r.error));
      return;
    }
    const std::uint64_t v = r.candidate.meta.model_version;
    if (!r.verdict.accepted) {
      ++rejected;
      const std::string base = fmt::format("{}/rejected/v{}-{}", store_dir, v, now_ns());
      model::save(r.candidate, base + ".myom");
      std::ofstream(base + ".reason.txt") << r.verdict.reason << "\n" << r.summary << "\n";
      log::warn("guard rejected candidate v{} after {:.1f} s ({}): {}; kept as {}.myom, v{} keeps serving", v, r.seconds,
                r.summary, r.verdict.reason, base, adapter.version());
      outcomes.push_back(fmt::format("{}: v{} rejected after {:.1f} s: {}", job_what, v, r.seconds, r.verdict.reason));
      return;
    }
    const std::string path = fmt::format("{}/models/v{}.myom", store_dir, v);
    const std::vector<std::uint8_t> bytes = model::serialize(r.candidate);
    if (bytes.size() > sizeof(msg::ModelUpdate{}.payload)) {
      ++rejected;
      log::error("candidate v{} is {} bytes; a ModelUpdate carries at most {}: not published", v, bytes.size(),
                 sizeof(msg::ModelUpdate{}.payload));
      return;
    }
    model::save(r.candidate, path);
    if (!r.optimizer.m.empty()) adapt::save_optimizer(path, r.optimizer);
    adapter.accept(r, path);
    ++accepted;
    auto u = model_out.loan();
    if (!u) {
      log::error("no shared-memory chunk for ModelUpdate v{}; it is saved as {} and loads on the next start", v, path);
      return;
    }
    start_trace(u->hdr, 0, now_ns(), -1, node.stage_id(), now_ns());
    u->version = v;
    u->architecture = 0;
    u->byte_length = static_cast<std::uint32_t>(bytes.size());
    std::memcpy(u->payload, bytes.data(), bytes.size());
    u->crc32 = adapt::crc32_ieee(0, u->payload, u->byte_length);
    u->reserved = 0;
    const bool subscribed = model_out.has_subscribers();
    std::move(u).publish();
    log::info("published model v{} ({} bytes) after {:.1f} s ({}): {}{}", v, bytes.size(), r.seconds, r.summary,
              r.verdict.reason, subscribed ? "" : " -- no subscriber now: it loads on the next start");
    outcomes.push_back(fmt::format("{}: v{} published after {:.1f} s: {}{}", job_what, v, r.seconds, r.verdict.reason,
                                   subscribed ? "" : " (no subscriber: it serves from the next start)"));
  };

  // The live path's latency, from the traces the predictions carry, while an adaptation runs and
  // while none does: [0] idle, [1] adapting. e2e: ingest's input to infer's output; compute: infer.
  LatencyHistogram e2e[2], infer_compute[2];
  // Window numbers restart at 0 when the whole graph restarts within a session; a killed adapt
  // that restarts sees them go on. The first window of this run tells which: numbers at or below
  // what the store holds are shifted past it, so a new run's windows never merge with old ones.
  std::optional<std::uint64_t> run_offset;
  // Decided by the first window (feature frame) only: a span may name earlier windows.
  auto window_of = [&](std::uint64_t w, bool decide = false) {
    if (!run_offset && !decide) return w;
    if (!run_offset) {
      run_offset = !session.row_of.empty() && w <= session.row_of.rbegin()->first ? session.row_of.rbegin()->first + 1 : 0;
      if (*run_offset > 0)
        log::info("window numbers restart at {} (a new run of session {}): stored as {} on", w, session.id, w + *run_offset);
      else if (!session.row_of.empty() && w > session.row_of.rbegin()->first + 1)
        log::warn("windows {}..{} went by while this stage was down: they are not in the session", session.row_of.rbegin()->first + 1,
                  w - 1);
    }
    return w + *run_offset;
  };
  bool features_end = false, predictions_end = false, labels_end = false;
  std::int64_t features_end_ns = 0;
  const auto end_wait_ns = static_cast<std::int64_t>(p.real("end_wait_s") * 1e9);
  while (node.running()) {
    node.wait();
    while (auto f = features_in.take()) {
      if ((f->hdr.flags & msg::flag_end_of_stream) != 0) {
        features_end = true;
        features_end_ns = now_ns();
      }
      if (f->n_values == 0) continue;
      if (f->feature_set != set_id || f->n_values != input_size) {
        ++other_sets;
        continue;
      }
      if (!adapt::finite_window(f->values, f->n_values)) {  // never stored, never trained on
        features_in.refuse();
        if (bad_windows++ == 0)
          log::error("window {}: a NaN or infinite feature value; refused (not stored, not trained on), and counted from "
                     "here", f->window_index);
        continue;
      }
      if (session.known && f->hdr.session_id != session.id) {
        if (adapter.busy()) finish_job();  // the old session's adaptation ends first
        if (policy == "session") {
          // Adapt on the day that ended, in the background while the next one streams; its
          // pseudo-labels join the source side once that adaptation is over.
          start_job("end of session");
        }
        const std::string done = fmt::format("{}/session-{}.log", store_dir, session.id);
        log::info("new session {} (was {}): the store of the last one is kept as {}", f->hdr.session_id, session.id, done);
        try {
          if (store) store->rotate(done);
        } catch (const Error& e) {
          log::error("{}", e.what());
        }
        pending_replay.push_back(pseudo_labelled(session, classes.size()));
        session.clear();
        session.target.example_size = input_size;
        run_offset = 0;  // a new session numbers its windows afresh
      }
      if (!session.known) {
        session.known = true;
        session.id = f->hdr.session_id;
        adapt::RecordWriter w;
        w.put<std::uint32_t>(session.id);
        put(rec_session, w);
      }
      const std::uint64_t wi = window_of(f->window_index, true);
      adapt::RecordWriter w;
      w.put<std::uint64_t>(wi).put<std::uint32_t>(f->hdr.session_id)
          .put<std::int32_t>(static_cast<std::int32_t>(f->hdr.recording_id)).put<std::uint32_t>(f->n_values)
          .put_floats(f->values, f->n_values);
      put(rec_feature, w);
      session.add_window(wi, static_cast<std::int32_t>(f->hdr.recording_id), f->values, f->n_values);
    }
    while (auto pr = predictions_in.take()) {
      if ((pr->hdr.flags & msg::flag_end_of_stream) != 0) predictions_end = true;
      if (pr->n_classes == 0) continue;
      if (const std::uint32_t nt = std::min(pr->hdr.n_trace, msg::max_trace); nt > 0) {
        const int busy = adapter.busy() && !adapter.done() ? 1 : 0;
        const auto& last_entry = pr->hdr.trace[nt - 1];
        if (last_entry.t_out_ns > 0) {
          e2e[busy].record(last_entry.t_out_ns - pr->hdr.trace[0].t_in_ns);
          infer_compute[busy].record(last_entry.t_out_ns - last_entry.t_in_ns);
        }
      }
      adapt::RecordWriter w;
      w.put<std::uint64_t>(window_of(pr->window_index)).put<std::uint64_t>(pr->model_version).put<std::int32_t>(pr->gesture)
          .put<std::uint32_t>(pr->n_classes).put_floats(pr->probabilities, std::min(pr->n_classes, msg::max_classes));
      put(rec_prediction, w);
      ++session.predictions;
    }
    while (auto s = labels_in.take()) {
      if ((s->hdr.flags & msg::flag_end_of_stream) != 0) {
        labels_end = true;
        continue;
      }
      if (const std::string why = adapt::span_problem(s->first_window, s->last_window, s->gesture, s->kind, classes.size());
          !why.empty()) {
        labels_in.refuse();
        if (bad_spans++ == 0) log::error("{}; refused (not stored, labels nothing), and counted from here", why);
        continue;
      }
      const std::uint64_t first = window_of(s->first_window), last = window_of(s->last_window);
      adapt::RecordWriter w;
      w.put<std::uint64_t>(first).put<std::uint64_t>(last).put<std::int32_t>(s->gesture)
          .put<std::uint32_t>(s->kind).put<std::uint64_t>(s->model_version);
      put(rec_span, w);
      session.spans.push_back({first, last, s->gesture, s->kind});
    }
    if (store && now_ns() >= next_sync) {
      store->sync();
      next_sync = now_ns() + 1'000'000'000;
    }
    if (adapter.busy() && adapter.done()) finish_job();

    const bool ended = features_end && ((predictions_end && labels_end) || now_ns() - features_end_ns > end_wait_ns);
    if (ended) {
      if (adapter.busy()) {
        log::info("end of stream: waiting for the running adaptation");
        while (!adapter.done() && node.running()) node.wait(50'000'000);
        if (!node.running()) adapter.abort();
        finish_job();
      }
      if ((policy == "end" || policy == "session") && node.running()) {
        if (start_job("end of stream")) {
          while (!adapter.done() && node.running()) node.wait(50'000'000);
          if (!node.running()) adapter.abort();
          finish_job();
        } else {
          log::info("end of stream: {} session windows, fewer than min_windows={}: no adaptation", session.windows.size(),
                    min_windows);
        }
      }
      break;
    }
    if (every_rows > 0 && session.windows.size() >= session.adapted_at + every_rows) start_job("every");
    if (policy == "command" && fs::exists(trigger_file)) {
      std::error_code ec;
      fs::remove(trigger_file, ec);
      if (!start_job("command")) log::warn("adapt.now: an adaptation is running or too few windows; ignored");
    }
  }
  if (adapter.busy()) {
    adapter.abort();
    finish_job();
  }
  if (store) store->sync();
  auto us = [](const LatencyHistogram& h, double q) { return static_cast<double>(h.quantile(q)) / 1e3; };
  log::info("live-path latency (ingest in -> infer out) without an adaptation running: p50 {:.1f} us p99 {:.1f} us "
            "max {:.1f} us over {} windows; with one running: p50 {:.1f} us p99 {:.1f} us max {:.1f} us over {} windows",
            us(e2e[0], 0.5), us(e2e[0], 0.99), us(e2e[0], 1.0), e2e[0].count(), us(e2e[1], 0.5), us(e2e[1], 0.99),
            us(e2e[1], 1.0), e2e[1].count());
  log::info("infer compute without an adaptation running: p50 {:.1f} us p99 {:.1f} us over {} windows; with one "
            "running: p50 {:.1f} us p99 {:.1f} us over {} windows",
            us(infer_compute[0], 0.5), us(infer_compute[0], 0.99), infer_compute[0].count(), us(infer_compute[1], 0.5),
            us(infer_compute[1], 0.99), infer_compute[1].count());
  fmt::print("{}: {} adaptations ({} published, {} rejected by the guard, {} failed), serving v{}\n", node.name(), jobs,
             accepted, rejected, failed, adapter.version());
  for (const auto& o : outcomes) fmt::print("  {}\n", o);
  fmt::print("  live path (ingest in -> infer out) p50/p99: {:.1f}/{:.1f} us over {} windows with no adaptation running, "
             "{:.1f}/{:.1f} us over {} with one\n",
             us(e2e[0], 0.5), us(e2e[0], 0.99), e2e[0].count(), us(e2e[1], 0.5), us(e2e[1], 0.99), e2e[1].count());
  std::fflush(stdout);
  log::info("end: {} windows, {} predictions, {} spans in the session ({} store failures, {} frames of other sets, {} "
            "windows and {} spans refused); {} adaptations: {} accepted, {} rejected by the guard, {} failed; serving v{}",
            session.windows.size(), session.predictions, session.spans.size(), store_failures, other_sets, bad_windows,
            bad_spans, jobs, accepted, rejected, failed, adapter.version());
  node.stop();
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-adapt",
                   "Keeps the session on disk, adapts the model in the background, guards and publishes it.", specs(),
                   run);
}
