// The adapt stage's worker (online_adapter.hpp).

#include "myoflow/adapt/online_adapter.hpp"

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "myoflow/adapt/methods.hpp"
#include "myoflow/adapt/train.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/text.hpp"

namespace myoflow::adapt {
namespace {

Examples concat_examples(const Examples& a, const Examples& b) {
  Examples e = a;
  e.x.insert(e.x.end(), b.x.begin(), b.x.end());
  e.recording.insert(e.recording.end(), b.recording.begin(), b.recording.end());
  return e;
}

}  // namespace

OnlineAdapter::OnlineAdapter(OnlineConfig cfg, model::ModelFile calibration, std::string calibration_path,
                             model::ModelFile served, Dataset source_train, Dataset source_val)
    : cfg_(std::move(cfg)), method_(find_method(cfg_.method)), calibration_(std::move(calibration)), calibration_path_(std::move(calibration_path)),
      served_(std::move(served)), source_train_(std::move(source_train)), source_val_(std::move(source_val)) {
  check(cfg_.guard);
  if (cfg_.heuristic) relabel::check_config(*cfg_.heuristic);
  relabel::check_config(cfg_.evidence);
  prior_ = class_prior(source_train_, calibration_.meta.n_classes());
  serving_calibration_ = served_.tensors.size() == calibration_.tensors.size() &&
                         served_.meta.training_data == calibration_.meta.training_data;
  start_accuracy_ = source_accuracy_own_bn(calibration_);
}

OnlineAdapter::~OnlineAdapter() {
  abort_ = true;
  if (thread_.joinable()) thread_.join();
}

void OnlineAdapter::start(OnlineJob job) {
  done_ = false;
  abort_ = false;
  job.served = served_;
  if (job.kind == OnlineJob::Kind::first_response && cfg_.try_previous && previous_) job.previous = previous_;
  thread_ = std::thread([this, j = std::move(job)]() mutable { work(std::move(j)); });
}

OnlineResult OnlineAdapter::collect() {
  thread_.join();
  done_ = false;
  return std::move(result_);
}

const model::ModelFile& OnlineAdapter::serve_calibration() {
  const std::uint64_t v = served_.meta.model_version + 1;
  served_ = calibration_;
  served_.meta.model_version = v;
  served_.meta.created_utc = runtime::utc_now_iso8601();
  serving_calibration_ = true;
  return served_;
}

void OnlineAdapter::add_replay(Dataset d) {
  if (d.size() > 0) replay_.push_back(std::move(d));
}

std::size_t OnlineAdapter::replay_windows() const {
  std::size_t n = 0;
  for (const auto& d : replay_) n += d.size();
  return n;
}

// A donning's batch-norm statistics belong to it: a model's weights are judged on the source
// with the source's statistics, so that target statistics alone never count as forgetting.
double OnlineAdapter::source_accuracy_own_bn(const model::ModelFile& m) const {
  auto net = model::network_from_model_file(m);
  if (source_train_.size() > 0) adabn(*net, source_train_);
  return source_accuracy(*net, source_val_);
}

void OnlineAdapter::work(OnlineJob job) {
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), cfg_.nice) != 0)
    log::warn("adaptation thread: setpriority failed: {}", std::strerror(errno));
  // Threads this one starts (the matrix products' helper) inherit the class and the nice value.
  const int policy = cfg_.sched == OnlineConfig::Sched::idle    ? SCHED_IDLE
                     : cfg_.sched == OnlineConfig::Sched::batch ? SCHED_BATCH
                                                                : SCHED_OTHER;
  sched_param no_priority{};  // the three classes have none
  if (sched_setscheduler(gettid(), policy, &no_priority) != 0)
    log::warn("adaptation thread: sched_setscheduler failed: {}; it keeps nice {}", std::strerror(errno), cfg_.nice);
  OnlineResult r;
  const std::int64_t t0 = runtime::now_ns();
  try {
    auto net = model::network_from_model_file(calibration_);
    const std::uint64_t v = job.version;
    const bool first = job.kind == OnlineJob::Kind::first_response;
    AdaBnConfig bn;
    bn.target_weight = static_cast<double>(job.train.size()) / (static_cast<double>(job.train.size()) + cfg_.prior_windows);
    // A short session's statistics shrink towards the source at the session's offset (or
    // towards the model's own); with no source windows there is nothing to move.
    if (cfg_.shifted_prior && source_train_.size() > 1) bn.shifted_from = &source_train_;
    const char* prior = bn.shifted_from != nullptr ? "the source moved by the session's offset" : "its own";
    if (first) {
      adabn(*net, job.train, bn);
      r.summary = fmt::format("the calibration model with batch-norm statistics {:.0f} % of the way from those of {} "
                              "to those of {} session windows", 100 * bn.target_weight, prior, job.train.size());
    } else {
      MethodInputs in;
      in.source = &source_train_;
      in.target = &job.train;
      in.replay = &replay_;
      in.resume = load_optimizer(calibration_path_);
      in.fit.max_epochs = cfg_.max_epochs;
      in.fit.patience = cfg_.patience;
      in.fit.seed = cfg_.seed;
      in.fit.progress = [this, v](const Progress& pr) {
        if (abort_) throw Aborted{};
        log::info("adapting v{}: {} epoch {}/{} train {:.4f} val {:.4f} lr {:.2e} {:.1f} s", v, pr.phase, pr.epoch + 1,
                  pr.max_epochs, pr.train_loss, pr.val_loss, pr.lr, pr.elapsed_s);
      };
      in.heuristic = cfg_.heuristic;
      in.hop_s = cfg_.hop_s;
      in.window_s = cfg_.window_s;
      in.bn_weight = bn.target_weight;  // the batch-norm steps a method ends with, shrunk as the first response's
      in.shifted_bn_prior = bn.shifted_from != nullptr;
      MethodResult mr = method_.run(*net, in);
      r.optimizer = std::move(mr.optimizer);
      r.summary = fmt::format("{} from the calibration model: {}; {} replayed windows", method_.name, mr.summary,
                              replay_windows());
      if (cfg_.target_bn && !method_.ends_with_bn) {
        // Shrunk as the first response's are (from its own: those of the batches it trained on).
        adabn(*net, job.train, bn);
        r.summary += fmt::format("; batch-norm statistics {:.0f} % of the way from those of {} to the session's",
                                 100 * bn.target_weight, prior);
      }
    }
    if (job.sabotage) {  // the test hook: a broken model the guard must refuse
      for (const auto& name : net->parameter_names())
        for (float& x : net->tensor_data(name)) x = 0.0f;
      net->parameters_changed();
      r.summary += "; then broken on purpose (fault hook)";
    }
    model::ModelMeta meta = calibration_.meta;
    meta.model_version = job.version;
    meta.created_utc = runtime::utc_now_iso8601();
    meta.training_data = fmt::format("{}; adapted online ({}) on {} windows of the session", calibration_.meta.training_data,
                                     first ? std::string_view("first response: adabn") : method_.name, job.train.size());
    std::erase_if(meta.extra, [](const auto& kv) { return kv.first.starts_with("online_"); });
    meta.extra.insert(meta.extra.end(), {{"online_kind", first ? "first_response" : "adaptation"},
                                         {"online_session", std::to_string(job.session)},
                                         {"online_judged_against", std::to_string(job.served.meta.model_version)}});
    r.candidate = model::to_model_file(*net, meta);
    std::optional<double> candidate_source;  // measured already when the first response chose
    if (job.previous) {
      // The last session's model, with this session's statistics shrunk as the calibration
      // model's are (from its own: those of the donning it served).
      auto prev = model::network_from_model_file(*job.previous);
      adabn(*prev, job.train, bn);
      const std::string* served_session = job.previous->meta.find_extra("online_session");
      model::ModelMeta pm = meta;
      pm.training_data = fmt::format("{}; served session {}, then batch-norm statistics of {} windows of session {}",
                                     job.previous->meta.training_data, served_session ? *served_session : "?",
                                     job.train.size(), job.session);
      const std::string base = fmt::format("previous v{}", job.previous->meta.model_version);
      model::ModelFile alt = model::to_model_file(*prev, pm);
      GuardMeasures mc = measure_guard(*net, *prev, source_val_, job.train, std::vector<std::int32_t>(job.train.size(), -1));
      mc.current_source_accuracy = source_accuracy_own_bn(r.candidate);
      mc.candidate_source_accuracy = source_accuracy_own_bn(alt);
      mc.start_source_accuracy = cfg_.start_bound ? start_accuracy_ : -1;
      mc.target = true;
      mc.served_target = measure_target(*net, job.train, cfg_.evidence, prior_);
      mc.candidate_target = measure_target(*prev, job.train, cfg_.evidence, prior_);
      mc.prior_floor = prior_distance_floor(cfg_.calibration_labels, prior_, job.train.size());
      const FirstChoice choice = choose_first_response(cfg_.guard, mc);
      auto mark = [&](model::ModelFile& f, const std::string& from, bool chosen) {
        f.meta.extra.insert(f.meta.extra.end(), {{"online_first_base", from}, {"online_first_chosen", chosen ? "true" : "false"}});
      };
      mark(r.candidate, "calibration", !choice.previous);
      mark(alt, base, choice.previous);
      if (choice.previous) {
        std::swap(r.candidate, alt);
        std::swap(net, prev);
        r.summary = fmt::format("the model that served the last session ({}) with batch-norm statistics {:.0f} % of the way "
                                "to those of {} session windows", base, 100 * bn.target_weight, job.train.size());
      }
      candidate_source = choice.previous ? mc.candidate_source_accuracy : mc.current_source_accuracy;
      r.alternative = std::move(alt);
      r.alternative_reason = choice.reason;
      r.alternative_verdict = choice.verdict;
      r.summary += "; " + choice.reason;
    }

    auto served = model::network_from_model_file(job.served);
    // A first response is judged without the online pseudo-labels: the model that made them
    // served another donning, so agreeing with them is no evidence on this one.
    const std::vector<std::int32_t> none(first ? job.train.size() : 0, -1);
    GuardMeasures m = measure_guard(*served, *net, source_val_, job.train, first ? none : job.pseudo);
    m.current_source_accuracy = source_accuracy_own_bn(job.served);
    m.candidate_source_accuracy = candidate_source ? *candidate_source : source_accuracy_own_bn(r.candidate);
    m.start_source_accuracy = cfg_.start_bound ? start_accuracy_ : -1;
    if (job.held_out.size() > 0) {
      // Stability and entropy on the held-out windows (the whole session if none is held out);
      // class shares over the whole session so far, since a few seconds hold only a few gestures
      // and their shares say nothing.
      m.target = true;
      m.served_target = measure_target(*served, job.held_out, cfg_.evidence, prior_);
      m.candidate_target = measure_target(*net, job.held_out, cfg_.evidence, prior_);
      if (job.train.size() < job.rows) {  // else the held-out windows are the whole session already
        const Examples all = concat_examples(job.train, job.held_out);
        m.served_target.prior_distance = measure_target(*served, all, cfg_.evidence, prior_).prior_distance;
        m.candidate_target.prior_distance = measure_target(*net, all, cfg_.evidence, prior_).prior_distance;
      }
      m.prior_floor = prior_distance_floor(cfg_.calibration_labels, prior_, job.rows);  // the session so far
      m.served_target.argmax.clear();
      m.candidate_target.argmax.clear();
    }
    r.verdict = judge(cfg_.guard, m);
    r.measures = m;
    // What the guard saw, beside the verdict, so that any rule can be replayed afterwards
    // against ground truth (myoflow eval kanoga-live prints them per candidate).
    const auto number = [](double x) { return fmt::format("{:.6f}", x); };
    auto& extra = r.candidate.meta.extra;
    extra.insert(extra.end(), {{"online_served_source_accuracy", number(m.current_source_accuracy)},
                               {"online_candidate_source_accuracy", number(m.candidate_source_accuracy)},
                               {"online_served_agreement", number(m.current_agreement)},
                               {"online_candidate_agreement", number(m.agreement)}});
    if (m.target)
      extra.insert(extra.end(), {{"online_served_prior_distance", number(m.served_target.prior_distance)},
                                 {"online_candidate_prior_distance", number(m.candidate_target.prior_distance)},
                                 {"online_prior_floor", number(m.prior_floor)},
                                 {"online_served_entropy", number(m.served_target.entropy)},
                                 {"online_candidate_entropy", number(m.candidate_target.entropy)},
                                 {"online_served_stability", number(m.served_target.stability)},
                                 {"online_candidate_stability", number(m.candidate_target.stability)}});
  } catch (const Aborted&) {
    r.failed = true;
    r.error = "stopped";
  } catch (const std::exception& e) {
    r.failed = true;
    r.error = e.what();
  }
  r.seconds = static_cast<double>(runtime::now_ns() - t0) / 1e9;
  result_ = std::move(r);
  done_ = true;
}

OnlineJob job_on(const OnlineSession& session, OnlineJob::Kind kind, double hold_out, std::uint64_t version) {
  OnlineJob job;
  job.kind = kind;
  job.version = version;
  job.rows = session.windows.size();
  job.session = session.id;
  const bool first = kind == OnlineJob::Kind::first_response;
  const std::size_t held = first ? 0 : static_cast<std::size_t>(std::floor(hold_out * static_cast<double>(job.rows)));
  const std::size_t train_rows = job.rows - held;
  job.train = session.rows(0, train_rows);
  // Nothing held out (hold_out 0, or a session too short for one window of it): the guard's
  // session measures are taken on the windows the method saw, as a first response's are.
  job.held_out = first || held == 0 ? job.train : session.rows(train_rows, job.rows);
  auto pseudo = session.pseudo();
  pseudo.resize(train_rows);
  job.pseudo = std::move(pseudo);
  return job;
}

}  // namespace myoflow::adapt
