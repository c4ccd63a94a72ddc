// `myoflow eval kanoga-live`: the self-calibration loop as it runs for a user, measured. For each
// subject, the real process graph of `myoflow demo --cross-day` (ingest -> features -> infer ->
// relabel -> adapt -> model -> infer, with a static infer beside it; RouDi and the stages as
// processes over shared memory) is calibrated on day 1 and streams the protocol's later days in
// order, each day a new session (its own session id: a new donning), every trial of the day in a
// seeded shuffled order, at a fast pace. The sinks score every window with the label the stream
// carries. Beside each day's live figures, the same subject and day offline (kanoga-crossday:
// adapt on trials 1-2, test on 3-4): no calibration, the same method with the same heuristic
// lengths, and recalibration (the day's labels), as floor, reference and ceiling.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "myoflow/eval/jobs.hpp"
#include "eval_protocols.hpp"
#include "myoflow/eval/report.hpp"
#include "myoflow/adapt/extracted.hpp"
#include "myoflow/adapt/guard.hpp"
#include "myoflow/adapt/train.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/model_file.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::tool {

using namespace eval;  // the harness (eval/): jobs, methods, reports, statistics, delays

namespace {

// The offline row that runs what the live stage runs: the stage's SCADANN uses the demo's
// heuristic lengths for 1.5-s gestures (0.5 s, 1 s, look-back 0.25 s).
std::string offline_twin(const std::string& live_method) {
  if (live_method == "scadann") return "scadann-short";  // scadann-bn and the others are their own twins
  return live_method;
}

// Every candidate the loop judged, scored afterwards against the labels of its day: its accuracy
// over the whole day against that of the model it was judged against (the one serving then).
struct Judged {
  int subject = 0, day = 0;
  std::uint64_t version = 0;
  std::string name;  // its file's stem: v<N> (accepted) or v<N>-<ns> (rejected; N is not consumed)
  std::string kind;
  bool accepted = false;
  double delta = 0;  // candidate - served, 0..1
  std::vector<std::string> evidence;  // the values of k_evidence, as the candidate's meta holds them ("" if absent)
  std::string prior_floor;            // online_prior_floor ("" if absent: a store written before it)
  std::string first_base;             // online_first_base: "calibration" or "previous v<N>" ("" if not tried)
  bool first_chosen = true;           // online_first_chosen: false for the first response not chosen
};

// What the guard measured (online_adapter.hpp), served model then candidate, as meta keys.
constexpr const char* k_evidence[] = {"prior_distance", "entropy", "stability", "agreement", "source_accuracy"};

std::vector<Judged> judge_candidates(const EvaluateOptions& o, int subject, const std::string& dir) {
  namespace fs = std::filesystem;
  std::map<std::uint64_t, std::string> accepted_paths;  // version -> file (models/)
  std::vector<std::pair<std::string, bool>> candidates;
  for (const char* sub : {"models", "rejected"}) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir + "/store/" + sub, ec)) {
      if (e.path().extension() != ".myom") continue;
      const bool acc = std::string(sub) == "models";
      candidates.emplace_back(e.path().string(), acc);
      if (acc) accepted_paths[model::load(e.path().string(), model::Trust::any).meta.model_version] = e.path().string();
    }
  }
  std::map<int, adapt::Dataset> days;
  std::vector<Judged> out;
  for (const auto& [path, acc] : candidates) {
    const model::ModelFile c = model::load(path, model::Trust::any);
    const std::string* kind = c.meta.find_extra("online_kind");
    const std::string* session = c.meta.find_extra("online_session");
    const std::string* against = c.meta.find_extra("online_judged_against");
    if (kind == nullptr || session == nullptr || against == nullptr) continue;  // a calibration model served again
    const std::uint64_t v = std::stoull(*against);
    const std::string served_path = v <= 1 ? dir + "/start.myom" : accepted_paths.count(v) ? accepted_paths.at(v) : "";
    if (served_path.empty()) continue;
    const int day = std::stoi(*session);
    if (!days.count(day)) {
      DataSpec spec;
      spec.features = "tsd";
      spec.filter = "none";
      spec.source = fmt::format("kanoga:{}?subject={}&day={}", o.data, subject, day);
      days[day] = labelled_only(load_data(spec, adapt::class_ids(c.meta)).data, "kanoga day");
    }
    auto a = model::network_from_model_file(c);
    auto b = model::network_from_model_file(model::load(served_path, model::Trust::any));
    Judged j;
    j.subject = subject;
    j.day = day;
    j.kind = *kind;
    j.accepted = acc;
    j.version = c.meta.model_version;
    j.name = std::filesystem::path(path).stem().string();
    for (const char* key : k_evidence)
      for (const char* side : {"served", "candidate"}) {
        const std::string* value = c.meta.find_extra(fmt::format("online_{}_{}", side, key));
        j.evidence.push_back(value ? *value : std::string());
      }
    if (const std::string* f = c.meta.find_extra("online_prior_floor")) j.prior_floor = *f;
    if (const std::string* f = c.meta.find_extra("online_first_base")) j.first_base = *f;
    if (const std::string* f = c.meta.find_extra("online_first_chosen")) j.first_chosen = *f == "true";
    j.delta = adapt::evaluate(*a, days[day]).accuracy - adapt::evaluate(*b, days[day]).accuracy;
    out.push_back(j);
  }
  std::sort(out.begin(), out.end(), [](const Judged& a, const Judged& b) {
    return a.version != b.version ? a.version < b.version : a.name < b.name;
  });
  return out;
}

}  // namespace

int run_kanoga_live(const EvaluateOptions& given) {
  EvaluateOptions o = given;
  const std::string method = o.methods.empty() ? "scadann-bn" : o.methods.front();
  if (o.methods.size() > 1) throw Error(Exit::usage, "kanoga-live runs one method (--methods {})", method);
  std::vector<int> subjects = o.subjects, days = o.days;
  if (o.quick && !o.lists_given) {  // the bundled subject's two unlabelled days
    // erase, not resize: GCC 12 misreads resize() here as an out-of-bounds write (-Warray-bounds).
    if (subjects.size() > 1) subjects.erase(subjects.begin() + 1, subjects.end());
    if (days.size() > 2) days.erase(days.begin() + 2, days.end());
  }
  const std::string twin = offline_twin(method);
  const std::vector<std::string> offline = {"none", twin, "recalibration"};
  const std::string work = make_work_dir(o.out_dir + "/live", "myoflow-live");

  struct Day {
    double live_static = 0, served = 0, off_none = 0, off_method = 0, off_recal = 0;
    double tail_static = 0, tail_served = 0;  // over trials 3-4, the offline test windows
    std::uint64_t windows = 0;
  };
  std::vector<std::vector<Day>> rows(subjects.size(), std::vector<Day>(days.size()));
  std::vector<Judged> judged;
  // Served - static by 5 s of the day: where in a day the loop gains (points, per bin, summed
  // over the days that reach it; each day counts once).
  constexpr double bin_s = 5.0;
  std::vector<double> bin_sum;
  std::vector<std::size_t> bin_days;
  Progress progress("kanoga-live", subjects.size() * (2 + days.size() * offline.size()));
  for (std::size_t si = 0; si < subjects.size(); ++si) {
    const int s = subjects[si];
    DemoOptions d;
    d.cross_day = true;
    d.train_source = fmt::format("kanoga:{}?subject={}&day=1", o.data, s);
    d.source = fmt::format("kanoga:{}?subject={}&day={}&order=shuffled&seed={}", o.data, s, fmt::join(days, ","), o.seed);
    d.method = method;
    d.seed = o.seed;  // the calibration model and the adaptations, as the offline protocol's training
    d.policy = o.policy;
    d.adapt_params = o.adapt_params;
    d.pace = o.pace;
    if (o.max_epochs > 0) d.epochs = o.max_epochs;
    d.timeout_s = 120.0 + 60.0 * static_cast<double>(days.size());
    const std::string dir = fmt::format("{}/subject{}", work, s);
    std::filesystem::remove_all(dir);  // a fresh store: the loop starts at day 1
    std::filesystem::create_directories(dir);
    const int code = run_live_graph(d, dir, false);
    if (code != 0) throw Error(Exit::software, "subject {}: the live graph ended with {} (logs in {})", s, code, dir);
    progress.step(fmt::format("subject {} live", s));
    const auto j = judge_candidates(o, s, dir);
    judged.insert(judged.end(), j.begin(), j.end());
    // The offline protocol tests on trials 3 and 4, which the shuffled order plays after trials 1
    // and 2 (it shuffles motions within a trial): a day's windows from the count of trials 1-2
    // on are the same windows the offline figures are scored on.
    std::map<std::int64_t, std::int64_t> tail_from;
    for (const int day : days) {
      DataSpec spec;
      spec.features = "tsd";
      spec.filter = "none";
      spec.source = fmt::format("kanoga:{}?subject={}&day={}&trials=1,2", o.data, s, day);
      tail_from[day] = static_cast<std::int64_t>(load_data(spec).data.size());
    }
    const double hop_ms = model::load(dir + "/start.myom", model::Trust::any).meta.hop_ms;
    if (!(hop_ms > 0))
      throw Error(Exit::software, "subject {}: the calibration model {}/start.myom names no hop (hop_ms {})", s, dir, hop_ms);
    const auto bin_windows = static_cast<std::int64_t>(std::lround(bin_s * 1e3 / hop_ms));
    const LiveScores sc = score_live_run(dir, tail_from, bin_windows);
    for (const auto& [session, bins] : sc.by_session_bin)
      for (std::size_t k = 0; k < bins.size(); ++k) {
        if (bins[k].labelled == 0) continue;
        if (bin_sum.size() <= k) {
          bin_sum.resize(k + 1, 0.0);
          bin_days.resize(k + 1, 0);
        }
        bin_sum[k] += bins[k].served_percent() - bins[k].static_percent();
        ++bin_days[k];
      }
    if (sc.unmatched > 0 || sc.served_windows != sc.static_windows)
      throw Error(Exit::software, "subject {}: {} served windows without a static twin (logs in {})", s, sc.unmatched, dir);
    for (std::size_t di = 0; di < days.size(); ++di) {
      const auto it = sc.by_session.find(days[di]);
      if (it == sc.by_session.end()) throw Error(Exit::software, "subject {}: no window of day {} reached the sinks", s, days[di]);
      rows[si][di].live_static = it->second.static_percent() / 100;
      rows[si][di].served = it->second.served_percent() / 100;
      rows[si][di].windows = it->second.labelled;
      const auto tail = sc.by_session_tail.find(days[di]);
      if (tail != sc.by_session_tail.end()) {
        rows[si][di].tail_static = tail->second.static_percent() / 100;
        rows[si][di].tail_served = tail->second.served_percent() / 100;
      }
    }
    const eval::SubjectResult r = eval::kanoga_subject(o, offline, days, s, progress);
    for (std::size_t di = 0; di < days.size(); ++di) {
      rows[si][di].off_none = r.acc.at("none").at(di);
      rows[si][di].off_method = r.acc.at(twin).at(di);
      rows[si][di].off_recal = r.acc.at("recalibration").at(di);
    }
    progress.step(fmt::format("subject {} offline", s));
  }
  progress.finish();

  Report report;
  const std::vector<std::string> cols = {"static (live)", "served (live)", "served - static", "none (offline)",
                                         twin + " (offline)", "recalibration (offline)", "static (live, trials 3-4)",
                                         "served (live, trials 3-4)", "windows"};
  auto cells = [](const std::vector<double>& v, std::uint64_t windows) {
    std::vector<std::string> c;
    for (std::size_t i = 0; i < v.size(); ++i) c.push_back(i == 2 ? fmt::format("{:+.2f}", 100 * v[i]) : fmt::format("{:.2f}", 100 * v[i]));
    c.push_back(std::to_string(windows));
    return c;
  };
  std::vector<std::pair<std::string, std::vector<std::string>>> table;
  std::vector<double> sum(8, 0.0);
  double worst = 1e9;
  std::size_t n = 0;
  std::uint64_t windows = 0;
  for (std::size_t si = 0; si < subjects.size(); ++si)
    for (std::size_t di = 0; di < days.size(); ++di) {
      const Day& x = rows[si][di];
      const std::vector<double> v = {x.live_static, x.served, x.served - x.live_static, x.off_none, x.off_method, x.off_recal,
                                     x.tail_static, x.tail_served};
      table.emplace_back(fmt::format("subject {} day {}", subjects[si], days[di]), cells(v, x.windows));
      for (std::size_t c = 0; c < v.size(); ++c) sum[c] += v[c];
      worst = std::min(worst, x.served - x.live_static);
      windows += x.windows;
      ++n;
    }
  for (double& v : sum) v /= static_cast<double>(std::max<std::size_t>(n, 1));
  table.emplace_back("mean", cells(sum, windows));
  report.text_table(fmt::format("kanoga-live: {} live at pace {} (policy {}); accuracy over every window of each day (%)",
                                method, o.pace, o.policy),
                    cols, table);
  report.text_table("kanoga-live: summary", {"points"},
                    {{"served mean - static mean", {fmt::format("{:+.2f}", 100 * (sum[1] - sum[0]))}},
                     {"worst day, served - static", {fmt::format("{:+.2f}", 100 * worst)}},
                     {fmt::format("served mean - offline {} mean", twin), {fmt::format("{:+.2f}", 100 * (sum[1] - sum[4]))}},
                     {fmt::format("served mean over trials 3-4 - offline {} mean (the same windows)", twin),
                      {fmt::format("{:+.2f}", 100 * (sum[7] - sum[4]))}},
                     {"recalibration mean - served mean", {fmt::format("{:+.2f}", 100 * (sum[5] - sum[1]))}}});
  {
    std::vector<std::string> bin_cols, gain, count;
    for (std::size_t k = 0; k < bin_sum.size(); ++k) {
      bin_cols.push_back(fmt::format("{:g}-{:g} s", bin_s * static_cast<double>(k), bin_s * static_cast<double>(k + 1)));
      gain.push_back(bin_days[k] ? fmt::format("{:+.1f}", bin_sum[k] / static_cast<double>(bin_days[k])) : "–");
      count.push_back(std::to_string(bin_days[k]));
    }
    report.text_table("kanoga-live: served - static by 5 s of the day (points, mean over the days that reach it)", bin_cols,
                      {{"served - static", gain}, {"days", count}});
  }
  // The guard against ground truth: a rule's decisions on the candidates it applies to.
  const std::vector<std::string> guard_columns = {"candidates", "accepted", "accepted, losing > 2 points", "rejected",
                                                  "rejected, gaining > 2 points", "mean change of the accepted (points)",
                                                  "sum of the accepted changes (points)"};
  const auto tally = [&](const auto& applies, const auto& accepts) {
    std::size_t n_acc = 0, n_rej = 0, acc_losing = 0, rej_gaining = 0;
    double acc_delta = 0;
    for (const auto& x : judged) {
      if (!applies(x)) continue;
      if (accepts(x)) {
        ++n_acc;
        acc_delta += x.delta;
        acc_losing += x.delta < -0.02 ? 1 : 0;
      } else {
        ++n_rej;
        rej_gaining += x.delta > 0.02 ? 1 : 0;
      }
    }
    const auto pct = [](std::size_t a, std::size_t b) { return b ? 100.0 * static_cast<double>(a) / static_cast<double>(b) : 0.0; };
    return std::vector<std::string>{std::to_string(n_acc + n_rej), std::to_string(n_acc),
                                    fmt::format("{} ({:.0f} %)", acc_losing, pct(acc_losing, n_acc)), std::to_string(n_rej),
                                    fmt::format("{} ({:.0f} %)", rej_gaining, pct(rej_gaining, n_rej)),
                                    n_acc ? fmt::format("{:+.2f}", 100 * acc_delta / static_cast<double>(n_acc)) : std::string("–"),
                                    fmt::format("{:+.1f}", 100 * acc_delta)};
  };
  const auto verdict = [](const Judged& x) { return x.accepted; };
  std::vector<std::pair<std::string, std::vector<std::string>>> guard;
  // A first response not chosen (previous_model=evidence) was never put to the guard.
  for (const std::string kind : {"first_response", "adaptation", "all"})
    guard.emplace_back(kind, tally([&](const Judged& x) { return x.first_chosen && (kind == "all" || x.kind == kind); }, verdict));
  report.text_table("kanoga-live: the guard against ground truth (each candidate and the model it was judged against, "
                    "scored over the whole day)",
                    guard_columns, guard);
  // Other label-free rules on the same adaptations, each "no worse than the served model" on one
  // measure. Only approximate: another rule would have served other models, and the later
  // candidates would have been judged against those.
  const auto value = [](const Judged& x, const char* key, bool candidate) {
    for (std::size_t i = 0; i < std::size(k_evidence); ++i)
      if (std::string_view(k_evidence[i]) == key) {
        const std::string& v = x.evidence[2 * i + (candidate ? 1 : 0)];
        return v.empty() ? std::numeric_limits<double>::quiet_NaN() : std::stod(v);
      }
    return std::numeric_limits<double>::quiet_NaN();
  };
  const auto replayable = [&](const Judged& x) {
    return x.kind == "adaptation" && !std::isnan(value(x, "prior_distance", true));
  };
  const auto no_worse = [&](const char* key, bool lower_is_better) {
    return [&value, key, lower_is_better](const Judged& x) {
      const double served = value(x, key, false), candidate = value(x, key, true);
      return lower_is_better ? candidate <= served : candidate >= served;
    };
  };
  // The stage's class-share test itself, at its default margin.
  const auto shares_test = [&value](const Judged& x) {
    return adapt::shares_pass(value(x, "prior_distance", true), value(x, "prior_distance", false),
                              x.prior_floor.empty() ? 0.0 : std::stod(x.prior_floor),
                              adapt::GuardConfig{}.max_prior_increase);
  };
  report.text_table(
      "kanoga-live: label-free rules replayed on the adaptations (each against the model serving then)", guard_columns,
      {{"the stage's verdict (every test)", tally(replayable, verdict)},
       {"class shares no farther from the prior than the served model's, or both within the calibration's floor (the "
        "stage's target test alone)",
        tally(replayable, shares_test)},
       {"class shares no farther from the prior, without the floor", tally(replayable, no_worse("prior_distance", true))},
       {"mean entropy no higher", tally(replayable, no_worse("entropy", true))},
       {"share kept by the stability heuristic no lower", tally(replayable, no_worse("stability", false))},
       {"agreement with the online pseudo-labels no lower", tally(replayable, no_worse("agreement", false))},
       {"every candidate accepted", tally(replayable, [](const Judged&) { return true; })}});
  // previous_model=evidence: each first response that also tried the last session's model, the
  // two scored against each other (both against the model serving then, so the difference is theirs).
  {
    std::size_t pairs = 0, chose_previous = 0, previous_lost = 0, calibration_lost = 0;
    double chosen_sum = 0, previous_sum = 0;
    for (const auto& x : judged) {
      if (x.first_base.empty() || !x.first_chosen) continue;
      const auto other = std::find_if(judged.begin(), judged.end(), [&](const Judged& y) {
        return y.subject == x.subject && y.day == x.day && y.version == x.version && !y.first_chosen && !y.first_base.empty();
      });
      if (other == judged.end()) continue;
      ++pairs;
      const bool prev = x.first_base != "calibration";
      const double gain = prev ? x.delta - other->delta : other->delta - x.delta;  // previous - calibration
      previous_sum += gain;
      if (prev) {
        ++chose_previous;
        chosen_sum += gain;
        previous_lost += gain < -0.02 ? 1 : 0;
      } else {
        calibration_lost += gain > 0.02 ? 1 : 0;
      }
    }
    if (pairs > 0)
      report.text_table(
          "kanoga-live: first responses that also tried the last session's model (previous_model=evidence), "
          "true accuracy over the day of the last session's model minus the calibration model's",
          {"points"},
          {{"first responses with both", {std::to_string(pairs)}},
           {"the last session's model chosen", {std::to_string(chose_previous)}},
           {"  of which it lost > 2 points", {std::to_string(previous_lost)}},
           {"the calibration model's chosen, where the last session's would have gained > 2 points",
            {std::to_string(calibration_lost)}},
           {"sum over the chosen ones (points)", {fmt::format("{:+.1f}", 100 * chosen_sum)}},
           {"sum had the last session's model always been chosen (points)", {fmt::format("{:+.1f}", 100 * previous_sum)}}});
  }
  // Every candidate with what the guard saw, so that another rule can be scored on the same run.
  std::vector<std::pair<std::string, std::vector<std::string>>> each;
  std::vector<std::string> columns = {"kind", "verdict", "first response from", "true change (points)"};
  for (const char* key : k_evidence)
    for (const char* side : {"served", "candidate"}) columns.push_back(fmt::format("{} {}", side, key));
  columns.push_back("prior_floor");
  for (const auto& x : judged) {
    std::vector<std::string> values = {x.kind, x.first_chosen ? (x.accepted ? "accepted" : "rejected") : "not chosen",
                                       x.first_base.empty() ? std::string("–") : x.first_base,
                                       fmt::format("{:+.2f}", 100 * x.delta)};
    values.insert(values.end(), x.evidence.begin(), x.evidence.end());
    values.push_back(x.prior_floor);
    each.emplace_back(fmt::format("subject {} day {} {}", x.subject, x.day, x.name), std::move(values));
  }
  report.text_table("kanoga-live: every candidate", columns, each);
  report.write(o.out_dir, "kanoga-live");
  log::info("kanoga-live: the graphs' logs and dumps are in {}", work);
  return 0;
}

}  // namespace myoflow::tool
