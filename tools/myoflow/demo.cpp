// `myoflow demo`: the main job of the README, the self-calibration loop on the bundled recording.
// Calibrates a TSD DNN on the participant's labelled `train` block (myoflow train, and the same
// windows as the source side: myoflow extract), then launches (pipeline::launch, as `myoflow
// launch` does)
//   ingest (the `test` block, unlabelled) -> filter -> features -> infer -> relabel -> adapt -> (model) -> infer
//                                                             \-> infer_static (the start model, never swapped)
// which ends by itself at the end of the stream. adapt adapts (SCADANN) every minute of data and
// publishes each candidate its guard accepts; infer swaps it in between two windows. At the end
// the served and the static predictions are compared window by window, per served version,
// against the ground truth the stream carries, beside the per-stage latency report.
// --cross-day does the same across days: the bundled Kanoga subject's day 1 labelled, days 2 and
// 3 (the armband put back on in other placements) unlabelled; each day gets a first response
// within seconds and adaptations within the day, each from the calibration model.

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "commands.hpp"
#include "myoflow/ingest/bundle.hpp"
#include "myoflow/pipeline/launcher.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/process.hpp"

namespace myoflow::tool {
using namespace runtime;

std::string make_work_dir(const std::string& requested, const char* prefix) {
  if (!requested.empty()) {
    std::filesystem::create_directories(requested);
    return requested;
  }
  std::string tmpl = (std::filesystem::temp_directory_path() / (std::string(prefix) + "-XXXXXX")).string();
  if (mkdtemp(tmpl.data()) == nullptr) throw Error(Exit::unavailable, "cannot create a folder under /tmp");
  return tmpl;
}

void print_node_outputs(const pipeline::Graph& g, const std::string& work_dir) {
  for (const auto& n : g.nodes) {
    const std::string path = work_dir + "/" + n.id + ".out";
    if (!std::filesystem::exists(path)) continue;
    if (const std::string out = read_file(path); !out.empty()) fmt::print("\n{}", out);
  }
  fmt::print("logs: {}\n", work_dir);
}

namespace {

pipeline::Node node(std::string id, std::string stage, std::vector<std::pair<std::string, std::string>> params) {
  pipeline::Node n;
  n.id = std::move(id);
  n.stage = std::move(stage);
  for (auto& [k, v] : params) n.params.push_back({k, v, {"myoflow demo", 0, 0}});
  return n;
}

// What differs between the two demonstrations: the 3DC participant within one visit (1000 Hz,
// band-pass filter, the paper's window lengths) and the Kanoga subject across days (200 Hz
// segments already filtered upstream, 150 ms windows, the heuristic's lengths shortened to fit
// 1.5-s segments, one adaptation per day). Every value here is a stage parameter.
struct Profile {
  std::string train_source, source, policy, pace;
  int epochs;
  bool filter;                          // a filter stage before features
  std::vector<std::string> train_args;  // extra `myoflow train` / `extract` options
  std::vector<std::pair<std::string, std::string>> features, relabel, adapt;
};

std::string bundled_kanoga_root() {
  return (std::filesystem::path(ingest::default_bundle_path()).parent_path() / "kanoga").string();
}

Profile profile_of(const DemoOptions& o) {
  Profile p;
  if (!o.cross_day) {
    p = {"bundled:?split=train", "bundled:?split=test", "every:60", "x10", 5, true, {}, {}, {}, {}};
  } else {
    const std::string k = "kanoga:" + bundled_kanoga_root() + "?subject=1&day=";
    // x4: a day (48 s of data) streams in 12 s. Each day is a new donning: the first response
    // (the calibration model with the day's batch-norm statistics) serves after its first 1.4-s
    // gesture (one hold of day 1), then SCADANN adapts the calibration model on the day so far, after 10 s and every 5 s: a
    // served model lags the day by the interval plus a training, which on a 48-s day of 1.4-s
    // gestures is what the early seconds lose (docs/results.md, "How often to adapt").
    p = {k + "1", k + "2,3&order=shuffled", "start:10,every:5", "x4", 30, false, {"--filter", "none"},
         {{"filter", "none"}, {"window_ms", "150"}, {"hop_ms", "50"}},
         {{"window_s", "0.5"}, {"max_unstable_s", "1"}, {"look_back_s", "0.25"}},
         {{"min_windows", "200"}, {"window_s", "0.5"}, {"max_unstable_s", "1"}, {"look_back_s", "0.25"}}};
  }
  if (!o.train_source.empty()) p.train_source = o.train_source;
  if (!o.source.empty()) p.source = o.source;
  if (!o.policy.empty()) p.policy = o.policy;
  if (!o.pace.empty()) p.pace = o.pace;
  if (o.epochs > 0) p.epochs = o.epochs;
  return p;
}

// The demo graph, written out here rather than read from pipeline/graphs/ (selfcal.yaml and
// kanoga-selfcal.yaml are the same loops) so that the demo runs from an installed copy too. The
// signal edges are lossless (overflow: block); what adapt reads drops the oldest of a deep queue
// instead, so the live path never waits for it.
pipeline::Graph demo_graph(const DemoOptions& o, const Profile& pr, const std::string& dir) {
  const std::string t = o.transport;
  const std::string model = dir + "/start.myom";
  const bool adapting = o.method != "off";
  // Cyclone cannot block a publisher over shared memory (the checker says so): over dds the
  // signal edges are deep queues instead.
  const std::string signal_overflow = t == "iox" ? "block" : "drop-oldest";
  auto with = [](std::vector<std::pair<std::string, std::string>> a, const std::vector<std::pair<std::string, std::string>>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  pipeline::Graph g;
  g.name = o.cross_day ? "demo-cross-day" : "demo";
  g.file = "myoflow demo";
  g.nodes.push_back(node("sink", "sink", {{"in", "predictions"}, {"in.transport", t}, {"in.depth", "256"},
                                          {"type", "Prediction"}, {"dump", dir + "/served"}}));
  if (adapting) {
    g.nodes.push_back(node("sink_static", "sink", {{"in", "predictions_static"}, {"in.transport", t}, {"in.depth", "256"},
                                                   {"type", "Prediction"}, {"report_s", "0"}, {"dump", dir + "/static"}}));
    pipeline::Node a = node("adapt", "adapt",
                            with({{"features", "features"}, {"features.transport", t}, {"features.depth", "256"},
                                  {"predictions", "predictions"}, {"predictions.transport", t}, {"predictions.depth", "256"},
                                  {"labels", "labels"}, {"labels.transport", t}, {"labels.depth", "256"},
                                  {"model", "model"}, {"model.transport", t}, {"source", dir + "/source"},
                                  {"model_file", model}, {"store", dir + "/store"}, {"method", o.method},
                                  {"policy", pr.policy}, {"max_epochs", std::to_string(pr.epochs)},
                                  {"seed", std::to_string(o.seed)}},
                                 pr.adapt));
    for (const std::string& kv : o.adapt_params) {  // --adapt key=value: in place of the demo's value, or added
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0)
        throw Error(Exit::usage, "--adapt {}: expected key=value (an adapt stage parameter, myoflow-adapt --describe)", kv);
      const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
      const auto it = std::find_if(a.params.begin(), a.params.end(), [&](const auto& p) { return p.key == key; });
      if (it != a.params.end())
        it->value = value;
      else
        a.params.push_back({key, value, {"myoflow demo --adapt", 0, 0}});
    }
    a.respawn = "on-failure";  // it resumes from its store
    a.required = false;        // the live path goes on without it
    g.nodes.push_back(a);
    g.nodes.push_back(node("relabel", "relabel",
                           with({{"in", "predictions"}, {"in.transport", t}, {"in.depth", "256"}, {"out", "labels"},
                                 {"out.transport", t}, {"method", "heuristic"}, {"look_back", "true"},
                                 {"wait_for_subscribers_s", "10"}},
                                pr.relabel)));
    g.nodes.push_back(node("infer_static", "infer",
                           {{"in", "features"}, {"in.transport", t}, {"in.depth", "256"}, {"out", "predictions_static"},
                            {"out.transport", t}, {"model", "model_static"}, {"model.transport", t},
                            {"model_file", model}, {"wait_for_subscribers_s", "10"}}));
  }
  g.nodes.push_back(node("infer", "infer", {{"in", "features"}, {"in.transport", t}, {"in.depth", "256"},
                                            {"out", "predictions"}, {"out.transport", t}, {"model", "model"},
                                            {"model.transport", t}, {"model_file", model},
                                            {"wait_for_subscribers_s", "10"}}));
  const std::string signal = pr.filter ? "filtered" : "raw";
  g.nodes.push_back(node("features", "features",
                         with({{"in", signal}, {"in.transport", t}, {"in.depth", "64"}, {"in.overflow", signal_overflow},
                               {"out", "features"}, {"out.transport", t}, {"sets", "tsd"},
                               {"wait_for_subscribers_s", "10"}},
                              pr.features)));
  if (pr.filter)
    g.nodes.push_back(node("filter", "filter", {{"in", "raw"}, {"in.transport", t}, {"in.depth", "64"},
                                                {"in.overflow", signal_overflow}, {"out", "filtered"}, {"out.transport", t},
                                                {"out.depth", "64"}, {"out.overflow", signal_overflow},
                                                {"wait_for_subscribers_s", "10"}}));
  g.nodes.push_back(node("ingest", "ingest", {{"source", pr.source}, {"out", "raw"}, {"out.transport", t},
                                              {"out.depth", "64"}, {"out.overflow", signal_overflow}, {"pace", pr.pace},
                                              {"session_ids", o.no_session_ids ? "none" : "keep"}}));
  // The live stages before everything else on the machine (as in selfcal.yaml): SCHED_FIFO, or
  // their normal class where that is refused. adapt keeps its own (its training runs SCHED_IDLE).
  if (o.live_sched != "inherit")
    for (auto& n : g.nodes)
      if (n.stage != "adapt") n.params.push_back({"sched.policy", o.live_sched, {"myoflow demo --live-sched", 0, 0}});
  return g;
}

// A sink's predictions.npy: per window session, window index, model version, label, decision.
struct Served {
  std::int64_t version;
  std::int32_t label, decision;
};
std::map<std::pair<std::int64_t, std::int64_t>, Served> read_predictions(const std::string& path) {
  const NpyArray a = read_npy(path);
  if (a.shape.size() != 2 || a.shape[1] != 5) throw Error(Exit::data, "{}: expected an n x 5 array", path);
  std::map<std::pair<std::int64_t, std::int64_t>, Served> out;
  for (std::size_t i = 0; i < a.shape[0]; ++i)
    out[{static_cast<std::int64_t>(a.at({i, 0})), static_cast<std::int64_t>(a.at({i, 1}))}] =
        Served{static_cast<std::int64_t>(a.at({i, 2})), static_cast<std::int32_t>(a.at({i, 3})),
               static_cast<std::int32_t>(a.at({i, 4}))};
  return out;
}

}  // namespace

void LiveScore::add(std::int32_t label, std::int32_t served, std::int32_t fixed) {
  ++windows;
  if (label < 0) return;
  ++labelled;
  served_right += served == label;
  static_right += fixed == label;
}

LiveScores score_live_run(const std::string& dir, const std::map<std::int64_t, std::int64_t>& tail_from,
                          std::int64_t bin_windows) {
  const auto served = read_predictions(dir + "/served/predictions.npy");
  const auto fixed = read_predictions(dir + "/static/predictions.npy");
  LiveScores out;
  std::map<std::int64_t, std::int64_t> first;  // session -> its first window index (numbers run on across sessions)
  for (const auto& [key, s] : served)
    if (!first.count(key.first)) first[key.first] = key.second;  // the map is ordered by (session, window)
  for (const auto& [key, s] : served) {
    const auto f = fixed.find(key);
    if (f == fixed.end()) {
      ++out.unmatched;
      continue;
    }
    out.by_version[key.first][s.version].add(s.label, s.decision, f->second.decision);
    out.by_session[key.first].add(s.label, s.decision, f->second.decision);
    out.all.add(s.label, s.decision, f->second.decision);
    const std::int64_t at = key.second - first[key.first];  // windows since the session's first
    if (const auto t = tail_from.find(key.first); t != tail_from.end() && at >= t->second)
      out.by_session_tail[key.first].add(s.label, s.decision, f->second.decision);
    if (bin_windows > 0) {
      auto& bins = out.by_session_bin[key.first];
      const auto k = static_cast<std::size_t>(at / bin_windows);
      if (bins.size() <= k) bins.resize(k + 1);
      bins[k].add(s.label, s.decision, f->second.decision);
    }
  }
  out.served_windows = served.size();
  out.static_windows = fixed.size();
  return out;
}

namespace {

// Served against static on the same windows, per session (a day) and served version: what each
// swap changed.
void print_comparison(const std::string& dir) {
  const LiveScores sc = score_live_run(dir);
  fmt::print("\nself-calibration: served model against the start model on the same windows (ground truth from the stream)\n");
  fmt::print("  {:<22} {:>8} {:>10} {:>10} {:>8}\n", "served by", "windows", "served %", "static %", "delta");
  auto line = [&](const std::string& name, const LiveScore& r) {
    fmt::print("  {:<22} {:>8} {:>10.2f} {:>10.2f} {:>+8.2f}\n", name, r.windows, r.served_percent(), r.static_percent(),
               r.served_percent() - r.static_percent());
  };
  const bool sessions = sc.by_version.size() > 1;
  for (const auto& [session, versions] : sc.by_version) {
    for (const auto& [v, r] : versions)
      line(fmt::format("{}v{}{}", sessions ? fmt::format("session {} ", session) : "", v, v == 1 ? " (start)" : ""), r);
    if (sessions) line(fmt::format("session {}", session), sc.by_session.at(session));
  }
  line("all", sc.all);
  if (sc.unmatched > 0 || sc.served_windows != sc.static_windows)
    fmt::print("  {} served windows without a static twin ({} served, {} static): a window was lost on one branch\n",
               sc.unmatched, sc.served_windows, sc.static_windows);
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

int run_live_graph(const DemoOptions& o, const std::string& dir, bool print) {
  if (o.transport != "iox" && o.transport != "dds")
    throw Error(Exit::usage, "--transport {} is not one of iox, dds", o.transport);
  if (o.epochs < 0) throw Error(Exit::usage, "--epochs {} must be at least 1", o.epochs);
  if (o.live_sched != "fifo" && o.live_sched != "inherit")
    throw Error(Exit::usage, "--live-sched {} is not one of fifo, inherit", o.live_sched);
  const Profile pr = profile_of(o);
  const std::string bin = executable_dir();
  // Calibration: a TSD DNN on the labelled session, and the same windows as adapt's source side.
  auto command = [&](std::vector<std::string> argv) {
    argv.insert(argv.begin(), bin + "/myoflow");
    argv.insert(argv.end(), pr.train_args.begin(), pr.train_args.end());
    return argv;
  };
  std::vector<std::pair<std::string, std::vector<std::string>>> steps = {
      {"calibrate-train", command({"train", "--source", pr.train_source, "--features", "tsd", "--arch", "tsd-dnn",
                                   "--seed", std::to_string(o.seed), "--out", dir + "/start.myom"})}};
  if (o.method != "off")
    steps.push_back({"calibrate-extract", command({"extract", "--source", pr.train_source, "--features", "tsd",
                                                   "--out", dir + "/source"})});
  for (const auto& [name, argv] : steps) {
    ChildProcess::Options po;
    po.stdout_path = dir + "/" + name + ".out";
    po.stderr_path = dir + "/" + name + ".log";
    auto p = ChildProcess::spawn(argv, po);
    const auto code = p.wait(600);
    if (!code || *code != 0)
      throw Error(Exit::software, "calibration step '{}' failed; its log:\n{}", name, read_file(po.stderr_path));
    const std::string out = read_file(po.stdout_path);
    log::info("{}", name == "calibrate-train" ? out.substr(out.rfind('\n', out.size() - 2) + 1) : first_line(out));
  }
  const auto g = demo_graph(o, pr, dir);
  pipeline::LaunchOptions lo;
  lo.bin_dir = bin;
  lo.work_dir = dir;
  lo.timeout_s = o.timeout_s;
  lo.quiet = !print || isatty(STDOUT_FILENO) == 0;  // the live view on a terminal; in a log, only the summary
  lo.web = o.web;
  lo.web_token = o.web_token;
  const int code = pipeline::launch(g, lo);
  if (print) print_node_outputs(g, dir);
  return code;
}

int run_demo(const DemoOptions& o) {
  const std::string dir = make_work_dir(o.work_dir, "myoflow-demo");
  const int code = run_live_graph(o, dir, true);
  if (code == 0 && o.method != "off") print_comparison(dir);
  return code;
}

}  // namespace myoflow::tool
