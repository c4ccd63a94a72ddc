// `myoflow bench latency`: see bench_latency.hpp. Each run is a pipeline::launch of the graph
// with the sink told to record every message's trace (records=); everything reported is
// computed afterwards from those records, so the numbers can be recomputed and checked from
// the files alone.

#include "bench_latency.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "myoflow/eval/algorithmic_delay.hpp"
#include "bench_report.hpp"
#include "commands.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/pipeline/check.hpp"
#include "myoflow/pipeline/launcher.hpp"
#include "myoflow/runtime/csv.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/plot/cdf.hpp"
#include "myoflow/sink/latency_stats.hpp"
#include "myoflow/sink/trace_records.hpp"

namespace myoflow::tool {

using namespace eval;  // the harness (eval/): jobs, methods, reports, statistics, delays
using namespace runtime;

namespace {

void set_param(pipeline::Node& n, const std::string& key, const std::string& value) {
  for (auto& p : n.params)
    if (p.key == key) {
      p.value = value;
      p.place = {"myoflow bench latency", 0, 0};
      return;
    }
  n.params.push_back({key, value, {"myoflow bench latency", 0, 0}});
}

pipeline::Node& only_node(pipeline::Graph& g, const std::string& stage, const std::string& wanted) {
  std::vector<pipeline::Node*> found;
  for (auto& n : g.nodes)
    if (n.stage == stage && (wanted.empty() || n.id == wanted)) found.push_back(&n);
  if (found.size() == 1) return *found.front();
  std::string ids;
  for (const auto* n : found) ids += (ids.empty() ? "" : ", ") + n->id;
  if (!wanted.empty()) throw Error(Exit::usage, "graph {}: no node '{}' of stage {}", g.file, wanted, stage);
  if (found.empty())
    throw Error(Exit::usage, "graph {} has no {} node: bench latency needs {} at its end of the path measured", g.file,
                stage, stage == "sink" ? "a sink" : "an ingest");
  throw Error(Exit::usage, "graph {} has {} {} nodes ({}): say which with --{}", g.file, found.size(), stage, ids, stage);
}

std::string param_or_default(const pipeline::Node& n, const pipeline::CheckResult& c, const std::string& key) {
  if (const auto* p = n.param(key)) return p->value;
  const auto it = c.stages.find(n.id);
  if (it != c.stages.end())
    if (const auto* sp = it->second.param(key)) return sp->default_value;
  return {};
}

// "4" and "x4" -> x4; realtime and fast as they are.
std::string pace_of(const std::string& rate) {
  if (rate == "realtime" || rate == "fast") return rate;
  const std::string n = !rate.empty() && (rate[0] == 'x' || rate[0] == 'X') ? rate.substr(1) : rate;
  char* end = nullptr;
  const double v = std::strtod(n.c_str(), &end);
  if (n.empty() || end != n.c_str() + n.size() || !(v > 0) || !std::isfinite(v))
    throw Error(Exit::usage, "--rate {}: give a factor of real time (4 or x4), realtime or fast", rate);
  return "x" + n;
}

struct SourceSummary {
  std::string description;
  double sample_rate_hz = 0, signal_s = 0;
  std::vector<std::size_t> samples;  // per recording played (the last one cut short by a duration)
};
SourceSummary summarise_source(const std::string& uri, double duration_s) {
  auto s = ingest::open_source(uri);
  SourceSummary r{s->info().description, s->info().sample_rate_hz, 0, {}};
  while (auto rec = s->next()) {
    r.samples.push_back(rec->n_samples());
    r.signal_s += static_cast<double>(rec->n_samples()) / rec->sample_rate_hz;
    if (duration_s > 0 && r.signal_s >= duration_s) break;
  }
  if (duration_s > 0) r.signal_s = std::min(r.signal_s, duration_s);
  return r;
}

// How many messages the sink should get from the recording: the windows a features stage cuts
// (window_ms every hop_ms, never across recordings), one message per window for a Prediction
// sink, one per feature set for a FeatureFrame sink. Known only for a whole source (no duration
// cut: ingest cuts blocks short at label changes, so where a duration ends is not a window count).
struct Expected {
  bool known = false;
  std::uint64_t messages = 0;
  std::string how;
};
Expected expected_messages(const pipeline::Graph& g, const pipeline::CheckResult& c, const SourceSummary& src,
                           const std::string& sink_type, double duration_s) {
  Expected e;
  const pipeline::Node* features = nullptr;
  int n_features = 0;
  for (const auto& n : g.nodes)
    if (n.stage == "features") {
      features = &n;
      ++n_features;
    }
  if (n_features != 1 || duration_s > 0 || (sink_type != "Prediction" && sink_type != "FeatureFrame")) return e;
  auto number = [&](const char* key) {  // NaN unless the whole text is a number
    const std::string text = param_or_default(*features, c, key);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    return !text.empty() && end == text.c_str() + text.size() ? v : std::nan("");
  };
  const double window_ms = number("window_ms"), hop_ms = number("hop_ms");
  if (!(window_ms > 0) || !(hop_ms > 0)) return e;
  const auto w = static_cast<std::size_t>(std::llround(window_ms * src.sample_rate_hz / 1e3));
  const auto h = static_cast<std::size_t>(std::llround(hop_ms * src.sample_rate_hz / 1e3));
  if (w == 0 || h == 0) return e;
  std::uint64_t windows = 0;
  for (const auto n : src.samples) windows += n >= w ? (n - w) / h + 1 : 0;
  std::size_t sets = 1;
  if (sink_type == "FeatureFrame")
    for (const char ch : param_or_default(*features, c, "sets")) sets += ch == ',' ? 1 : 0;
  e.known = true;
  e.messages = windows * sets;
  e.how = fmt::format("{} windows of {} samples every {} in the {} recordings played{}", windows, w, h,
                      src.samples.size(), sets > 1 ? fmt::format(", {} feature sets each", sets) : std::string());
  return e;
}

// The load of --stress: `myoflow adapt` at lower priority, started again each time it ends,
// until stop().
class StressLoad {
 public:
  StressLoad(std::vector<std::string> argv, std::string log) : argv_(std::move(argv)), log_(std::move(log)) {
    thread_ = std::thread([this] { loop(); });
  }
  StressLoad(const StressLoad&) = delete;
  StressLoad& operator=(const StressLoad&) = delete;
  ~StressLoad() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  int started() const noexcept { return started_; }
  int completed() const noexcept { return completed_; }
  int failed() const noexcept { return failed_; }
  double cpu_s() const noexcept { return cpu_s_; }
  double wall_s() const noexcept { return wall_s_; }

 private:
  void loop() {
    const auto t0 = std::chrono::steady_clock::now();
    while (!stop_) {
      ChildProcess::Options po;
      po.stdout_path = log_ + ".out";
      po.stderr_path = log_;
      ChildProcess p;
      try {
        p = ChildProcess::spawn(argv_, po);
      } catch (const Error& e) {
        log::error("stress load could not start: {}", e.what());
        ++failed_;
        break;
      }
      ++started_;
      double last_cpu = 0;
      std::optional<int> code;
      while (!stop_ && !(code = p.wait(0.1))) last_cpu = std::max(last_cpu, cpu_seconds(p.pid()));
      if (!code) {
        last_cpu = std::max(last_cpu, cpu_seconds(p.pid()));
        p.stop(2);
      } else if (*code == 0) {
        ++completed_;
      } else {
        ++failed_;
        log::error("stress load exited with {}; its log: {}", *code, log_);
        cpu_s_ += last_cpu;
        break;  // a failing load would only spin
      }
      cpu_s_ += last_cpu;
    }
    wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  std::vector<std::string> argv_;
  std::string log_;
  std::atomic<bool> stop_{false};
  std::atomic<int> started_{0}, completed_{0}, failed_{0};
  std::atomic<double> cpu_s_{0}, wall_s_{0};
  std::thread thread_;
};

struct StageRow {
  std::uint32_t stage_id = 0;
  std::string node, topic, direction;
  bool final = false;
  std::uint64_t messages = 0, dropped = 0, gaps = 0, out_of_order = 0;
  std::int64_t uptime_ns = 0, cpu_ns = 0;
};

std::vector<StageRow> read_stages_csv(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(Exit::data, "cannot read {}: did the sink run with records=?", path);
  const runtime::CsvTable t = runtime::read_csv(path);
  if (t.columns.size() != 12) throw Error(Exit::data, "{}: {} columns where the sink writes 12", path, t.columns.size());
  std::vector<StageRow> rows;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& f = t.rows[r];
    try {
      rows.push_back({static_cast<std::uint32_t>(std::stoul(f[0])), f[1], f[3], f[4], f[2] == "1", std::stoull(f[6]),
                      std::stoull(f[7]), std::stoull(f[8]), std::stoull(f[9]), std::stoll(f[10]), std::stoll(f[11])});
    } catch (const std::exception&) {
      throw Error(Exit::data, "{}:{}: a count is not a number", path, t.lines[r]);
    }
  }
  return rows;
}

// One node's CPU over a run: its process's CPU time (all threads) over its lifetime, from its
// last StageStats; per message, over the messages on its first output (its input for the sink).
struct CpuRow {
  std::string node;
  double uptime_s = 0, cpu_s = 0;
  std::uint64_t messages = 0;
  double share() const noexcept { return uptime_s > 0 ? cpu_s / uptime_s : 0; }
  double us_per_message() const noexcept { return messages > 0 ? cpu_s * 1e6 / static_cast<double>(messages) : 0; }
};

std::vector<CpuRow> cpu_rows(const std::vector<StageRow>& stages) {
  std::vector<CpuRow> rows;
  std::map<std::uint32_t, std::size_t> at;
  for (const auto& s : stages) {
    auto [it, fresh] = at.try_emplace(s.stage_id, rows.size());
    if (fresh) rows.push_back({s.node, static_cast<double>(s.uptime_ns) / 1e9, static_cast<double>(s.cpu_ns) / 1e9, 0});
    CpuRow& c = rows[it->second];
    if (s.direction == "out" && c.messages == 0) c.messages = s.messages;
  }
  for (auto& c : rows)
    if (c.messages == 0)
      for (const auto& s : stages)
        if (s.node == c.node && s.direction == "in") c.messages = std::max(c.messages, s.messages);
  return rows;
}

struct Run {
  std::string name;
  int exit_code = 0;
  double wall_s = 0;
  std::vector<sink::TraceRecord> records;
  std::vector<StageRow> stages;
  std::vector<CpuRow> cpu;  // per stage, from `stages`
  sink::RunLatency latency;
  std::uint64_t published_upstream = 0;  // by the node feeding the sink (its last StageStats)
  bool published_final = false;
  StageRow sink_row;
  std::uint64_t dropped_in_graph = 0, gaps_in_graph = 0;
  std::string stress_note;
  std::string load_after;  // /proc/loadavg's 1-minute figure as the run ended: what else ran
};

std::string load_1min() {
  std::ifstream in("/proc/loadavg");
  std::string first;
  in >> first;
  return first.empty() ? "?" : first;
}

Run measure(const std::string& name, pipeline::Graph g, pipeline::Node& sink_node, const std::string& out,
            const std::string& work, double timeout_s) {
  Run r;
  r.name = name;
  const std::string records = out + "/" + name;
  std::filesystem::remove_all(records);
  set_param(sink_node, "records", records);
  // Copy the node back into the graph we launch (sink_node belongs to the caller's graph).
  for (auto& n : g.nodes)
    if (n.id == sink_node.id) n = sink_node;
  pipeline::LaunchOptions lo;
  lo.bin_dir = executable_dir();
  lo.work_dir = work + "/" + name;
  lo.timeout_s = timeout_s;
  lo.quiet = true;
  log::info("{} run: launching {} (logs in {})", name, g.file, lo.work_dir);
  const auto t0 = std::chrono::steady_clock::now();
  r.exit_code = pipeline::launch(g, lo);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.load_after = load_1min();
  if (r.exit_code != 0)
    throw Error(static_cast<Exit>(r.exit_code), "the {} run of {} ended with exit code {}; the nodes' logs are in {}",
                name, g.file, r.exit_code, lo.work_dir);
  r.records = sink::read_records_csv(records + "/records.csv");
  r.stages = read_stages_csv(records + "/stages.csv");
  r.cpu = cpu_rows(r.stages);
  return r;
}

void summarise(Run& r, const std::string& sink_id, const std::string& sink_topic, std::int64_t tolerance_ns) {
  std::map<std::uint16_t, std::string> names;
  for (const auto& s : r.stages) names[static_cast<std::uint16_t>(s.stage_id)] = s.node;
  r.latency = sink::analyse(r.records, names, sink_id, tolerance_ns);
  for (const auto& s : r.stages) {
    if (s.node == sink_id && s.direction == "in" && s.topic == sink_topic) r.sink_row = s;
    if (s.node != sink_id && s.direction == "out" && s.topic == sink_topic) {
      r.published_upstream = s.messages;
      r.published_final = s.final;
    }
    r.dropped_in_graph += s.dropped;
    if (s.node != sink_id) r.gaps_in_graph += s.gaps;
  }
}

std::string svg_of(const std::string& title, const std::vector<const Run*>& runs) {
  plot::CdfPanel compute{"compute per stage", {}}, hops{"transport per hop, and end to end", {}};
  for (std::size_t k = 0; k < runs.size(); ++k) {
    int colour = 0;
    for (const auto& s : runs[k]->latency.series) {
      plot::CdfCurve c{s.name + (k > 0 ? ", " + runs[k]->name : ""), s.ns, colour++, k > 0};
      (s.kind == "compute" ? compute : hops).curves.push_back(std::move(c));
    }
  }
  return plot::cdf_svg(title, {compute, hops});
}

}  // namespace

// The model of every infer node whose model_file is missing: an LDA fitted on `source` with the
// features the graph feeds that node (its features stage's set, windows and filter), written to
// model_file, as the graph file's comment says to do by hand. So the bench runs on a fresh clone.
void calibrate_missing_models(const pipeline::Graph& g, const pipeline::CheckResult& c, const std::string& source,
                              const std::string& work) {
  for (const auto& n : g.nodes) {
    if (n.stage != "infer") continue;
    const std::string model = param_or_default(n, c, "model_file");
    if (model.empty() || std::filesystem::exists(model)) continue;
    if (source.empty())
      throw Error(Exit::usage, "infer node '{}': model_file {} does not exist (calibrate it as the graph's comment says, "
                               "or let --calibrate do it)", n.id, model);
    const pipeline::Node* feats = nullptr;
    for (const auto& e : c.edges)
      if (e.to_node == n.id && e.type == "FeatureFrame")
        for (const auto& m : g.nodes)
          if (m.id == e.from_node && m.stage == "features") feats = &m;
    if (feats == nullptr)
      throw Error(Exit::usage, "infer node '{}': model_file {} does not exist, and no features node feeds it to calibrate "
                               "one from", n.id, model);
    ExtractOptions ex;
    ex.source = source;
    ex.sets = {param_or_default(*feats, c, "sets")};
    if (ex.sets.front().find(',') != std::string::npos)
      throw Error(Exit::usage, "infer node '{}': model_file {} does not exist, and its features node computes several sets "
                               "({}): calibrate it by hand", n.id, model, ex.sets.front());
    ex.window_ms = std::stod(param_or_default(*feats, c, "window_ms"));
    ex.hop_ms = std::stod(param_or_default(*feats, c, "hop_ms"));
    // The features stage's own filter, or, where it filters nothing, the filter stage before it.
    ex.filter = param_or_default(*feats, c, "filter");
    if (ex.filter == "none")
      for (const auto& e : c.edges)
        if (e.to_node == feats->id)
          for (const auto& m : g.nodes)
            if (m.id == e.from_node && m.stage == "filter") ex.filter = "streaming";
    const std::string ex_dir = work + "/calibration-" + n.id;
    log::info("infer node '{}': {} does not exist; calibrating an LDA on {} ({} features, filter {}) into it", n.id,
              model, source, ex.sets.front(), ex.filter);
    if (const int code = run_extract(ex, ex_dir); code != 0)
      throw Error(static_cast<Exit>(code), "calibrating infer node '{}': extracting {} failed", n.id, source);
    const auto info = ingest::open_source(source)->info();
    FitLdaOptions fl;
    fl.features = ex_dir + "/" + ex.sets.front() + ".npy";
    fl.labels = ex_dir + "/labels.npy";
    fl.out = model;
    fl.common.feature_set = ex.sets.front();
    fl.common.filter = ex.filter;
    fl.common.window_ms = ex.window_ms;
    fl.common.hop_ms = ex.hop_ms;
    fl.common.sample_rate_hz = info.sample_rate_hz;
    fl.common.n_channels = info.n_channels;
    fl.common.training_data = source;
    if (const auto dir = std::filesystem::path(model).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
    if (const int code = run_fit_lda(fl); code != 0)
      throw Error(static_cast<Exit>(code), "calibrating infer node '{}': fitting the LDA failed", n.id);
  }
}

int run_bench_latency(const BenchLatencyOptions& o) {
  pipeline::Graph g = pipeline::load_graph(o.graph);
  pipeline::apply_overrides(g, o.overrides);
  pipeline::Node& sink_node = only_node(g, "sink", o.sink);
  pipeline::Node& ingest_node = only_node(g, "ingest", "");
  if (o.duration_s < 0) throw Error(Exit::usage, "--duration {}: give seconds of signal, or 0 for all", o.duration_s);
  if (o.duration_s > 0) set_param(ingest_node, "duration_s", fmt::format("{}", o.duration_s));
  if (!o.rate.empty()) set_param(ingest_node, "pace", pace_of(o.rate));
  const std::string bin = executable_dir();
  const pipeline::CheckResult checked = pipeline::checked_graph(g, bin);
  const pipeline::Graph resolved = pipeline::substituted(g);
  const pipeline::Node* ingest_resolved = nullptr;
  for (const auto& n : resolved.nodes)
    if (n.id == ingest_node.id) ingest_resolved = &n;
  const std::string source = param_or_default(*ingest_resolved, checked, "source");
  const std::string pace = param_or_default(*ingest_resolved, checked, "pace");
  const std::string sink_topic = param_or_default(sink_node, checked, "in");
  const std::string sink_type = param_or_default(sink_node, checked, "type");
  const SourceSummary src = summarise_source(source, o.duration_s);
  const auto delays = algorithmic_delay(resolved, checked, sink_node.id, src.sample_rate_hz);
  const Expected expected = expected_messages(resolved, checked, src, sink_type, o.duration_s);

  const std::string out = results_dir(o.out_dir);
  const std::string work = make_work_dir(o.work_dir, "myoflow-bench-latency");
  calibrate_missing_models(resolved, checked, o.calibrate, work);
  timespec res{};
  clock_getres(CLOCK_MONOTONIC, &res);
  const std::int64_t tolerance_ns = std::int64_t{res.tv_sec} * 1'000'000'000 + res.tv_nsec;

  std::vector<Run> runs;
  runs.push_back(measure("normal", g, sink_node, out, work, o.timeout_s));
  if (o.stress) {
    // A model to adapt: a short supervised training on the stress source (not measured).
    const std::string start_model = work + "/stress-start.myom";
    ChildProcess::Options po;
    po.stdout_path = work + "/stress-train.out";
    po.stderr_path = work + "/stress-train.log";
    auto train = ChildProcess::spawn({bin + "/myoflow", "train", "--source", o.stress_source, "--arch", "tsd-dnn",
                                      "--features", "tsd", "--max-epochs", "3", "--quiet", "--out", start_model},
                                     po);
    if (const auto code = train.wait(600); !code || *code != 0)
      throw Error(Exit::software, "--stress: training the model to adapt failed; its log:\n{}", read_file(po.stderr_path));
    StressLoad load({"nice", "-n", std::to_string(o.stress_nice), bin + "/myoflow", "adapt", "--model", start_model,
                     "--source", o.stress_source, "--target", o.stress_target, "--method", o.stress_method, "--quiet",
                     "--out", work + "/stress-adapted.myom"},
                    work + "/stress-adapt.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the load is training before the graph starts
    runs.push_back(measure("stress", g, sink_node, out, work, o.timeout_s));
    load.stop();
    if (load.started() == 0 || (load.failed() > 0 && load.completed() == 0 && load.cpu_s() < 1.0))
      throw Error(Exit::software, "--stress: the adaptation load did not run; its log: {}", work + "/stress-adapt.log");
    runs.back().stress_note = fmt::format(
        "`myoflow adapt --method {}` (TSD DNN, {} -> {}) under `nice -n {}`, restarted whenever it finished: {} "
        "started, {} finished, {:.1f} CPU-s over {:.1f} s ({:.2f} cores on average)",
        o.stress_method, o.stress_source, o.stress_target, o.stress_nice, load.started(), load.completed(), load.cpu_s(),
        load.wall_s(), load.wall_s() > 0 ? load.cpu_s() / load.wall_s() : 0.0);
  }
  for (auto& r : runs) summarise(r, sink_node.id, sink_topic, tolerance_ns);

  // ---- files -------------------------------------------------------------------------------
  std::vector<sink::NamedRun> named;
  for (const auto& r : runs) named.push_back({r.name, &r.latency});
  std::ofstream(out + "/results.csv") << sink::results_csv(named);

  std::string runs_csv =
      "run,messages,markers,incomplete,other_path,span_s,msg_per_s,published_upstream,received,lost,sink_gaps,"
      "sink_out_of_order,sink_refused,graph_dropped,graph_gaps,sum_mismatches,max_abs_residual_ns,clock_resolution_ns,"
      "mean_sum_us,mean_end_to_end_us,wall_s,load_1min_after,expected,missing\n";
  for (const auto& r : runs) {
    const auto& l = r.latency;
    double mean_sum = 0;
    for (const auto& s : l.series)
      if (s.kind != "end to end") mean_sum += sink::quantiles(s.ns).mean / 1e3;
    const double mean_e2e = sink::quantiles(l.series.back().ns).mean / 1e3;
    runs_csv += fmt::format("{},{},{},{},{},{:.3f},{:.2f},{},{},{},{},{},{},{},{},{},{},{},{:.3f},{:.3f},{:.1f},{},{},{}\n", r.name,
                            l.messages, l.markers, l.incomplete, l.other_path, l.span_s(), l.throughput_hz(),
                            r.published_upstream, r.sink_row.messages,
                            static_cast<std::int64_t>(r.published_upstream) - static_cast<std::int64_t>(r.sink_row.messages),
                            r.sink_row.gaps, r.sink_row.out_of_order, r.sink_row.dropped, r.dropped_in_graph,
                            r.gaps_in_graph, l.sum_mismatches, l.max_abs_residual_ns, tolerance_ns, mean_sum, mean_e2e,
                            r.wall_s, r.load_after, expected.known ? std::to_string(expected.messages) : std::string(),
                            expected.known ? std::to_string(static_cast<std::int64_t>(expected.messages) -
                                                            static_cast<std::int64_t>(l.messages))
                                           : std::string());
  }
  std::ofstream(out + "/runs.csv") << runs_csv;

  std::string cpu_csv = "run,node,uptime_s,cpu_s,cpu_share,messages,cpu_us_per_message\n";
  for (const auto& r : runs)
    for (const auto& c : r.cpu)
      cpu_csv += fmt::format("{},{},{:.3f},{:.4f},{:.5f},{},{:.2f}\n", r.name, c.node, c.uptime_s, c.cpu_s, c.share(),
                             c.messages, c.us_per_message());
  std::ofstream(out + "/cpu.csv") << cpu_csv;

  std::string delay_csv = "node,what,ms,on_path,detail\n";
  for (const auto& d : delays)
    delay_csv += fmt::format("{},{},{:.4f},{},\"{}\"\n", d.node, d.what, d.ms, d.on_path ? 1 : 0, d.detail);
  std::ofstream(out + "/delay.csv") << delay_csv;

  std::string cpu_line;
  std::ofstream(out + "/machine.txt") << machine_summary(work, o.command_line, o.graph, cpu_line);
  std::vector<const Run*> run_ptrs;
  for (const auto& r : runs) run_ptrs.push_back(&r);
  std::ofstream(out + "/cdf.svg") << svg_of(fmt::format("Latency CDF: graph {}, {} s of signal at {}{}", g.name,
                                                        fmt::format("{:.1f}", src.signal_s), pace,
                                                        o.stress ? " (dashed: under --stress)" : ""),
                                            run_ptrs);

  // ---- results.md --------------------------------------------------------------------------
  std::string md = fmt::format("# Latency of graph `{}`\n\n", g.name);
  md += fmt::format("Command: `{}`  \nMachine: {} (machine.txt)  \nGraph: `{}`; the sink `{}` reads `{}` ({}).  \n",
                    o.command_line, cpu_line, o.graph, sink_node.id, sink_topic, sink_type);
  md += fmt::format("Recording: {}, {:.1f} s of signal at {} Hz, pace {}.\n\n", src.description, src.signal_s,
                    src.sample_rate_hz, pace);
  md += "## Compute per stage, transport per hop, end to end\n\n";
  md += "From every message's trace (`<run>/records.csv`), exact order statistics (nearest rank) over all messages "
        "that reached the sink with a payload; end to end runs from the first stage's input stamp to the sink's take. "
        "p99.9 is a distinct order statistic only with 1000 messages or more (below, it is the max).\n\n";
  md += sink::markdown_table(named);
  md += "\nPercentiles do not add up: each row's p50 is another message's, so the stages' p50s need not sum to the "
        "end-to-end p50. What adds up is each message's own breakdown, and therefore the means:\n\n";
  for (const auto& r : runs) {
    const auto& l = r.latency;
    double mean_sum = 0;
    for (const auto& s : l.series)
      if (s.kind != "end to end") mean_sum += sink::quantiles(s.ns).mean;
    md += fmt::format("- {}: {} of {} messages have stages + hops == end to end within the clock's resolution ({} ns; "
                      "largest |difference| {} ns); sum of the means {:.3f} µs, mean end to end {:.3f} µs.\n",
                      r.name, l.messages - l.sum_mismatches, l.messages, tolerance_ns, l.max_abs_residual_ns,
                      mean_sum / 1e3, sink::quantiles(l.series.back().ns).mean / 1e3);
  }
  md += "\n## Throughput, drops and gaps\n\n";
  md += "| run | messages | expected | over s | msg/s | published to the sink | received | lost | gaps at the sink | out of "
        "order | refused | dropped in the graph | gaps in the graph | wall s | load after |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : runs)
    md += fmt::format("| {} | {} | {} | {:.2f} | {:.1f} | {}{} | {} | {} | {} | {} | {} | {} | {} | {:.1f} | {} |\n", r.name,
                      r.latency.messages, expected.known ? std::to_string(expected.messages) : "?", r.latency.span_s(), r.latency.throughput_hz(), r.published_upstream,
                      r.published_final ? "" : " (not final)", r.sink_row.messages,
                      static_cast<std::int64_t>(r.published_upstream) - static_cast<std::int64_t>(r.sink_row.messages),
                      r.sink_row.gaps, r.sink_row.out_of_order, r.sink_row.dropped, r.dropped_in_graph, r.gaps_in_graph,
                      r.wall_s, r.load_after);
  md += "\nCounts include the end-of-stream marker each stage forwards (";
  for (std::size_t i = 0; i < runs.size(); ++i)
    md += fmt::format("{}{}: {}", i ? ", " : "", runs[i].name, runs[i].latency.markers);
  md += "); \"dropped\" and \"gaps\" in the graph sum every port of every stage, from each stage's last StageStats "
        "(`<run>/stages.csv`); \"load after\" is the machine's 1-minute load average as the run ended (other work "
        "on the machine shows there; this one has " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " CPUs).";
  md += expected.known ? " Expected: " + expected.how + "."
                       : " Expected: not known (a --duration cut, or no single features stage before a Prediction or "
                         "FeatureFrame sink).";
  for (const auto& r : runs) {
    std::string where;
    for (const auto& s : r.stages)
      if (s.dropped + s.gaps > 0)
        where += fmt::format("{}{} {} {}: {} dropped, {} gaps", where.empty() ? "" : "; ", s.node, s.direction, s.topic,
                             s.dropped, s.gaps);
    if (!where.empty()) md += fmt::format(" Where, {}: {}.", r.name, where);
  }
  for (const auto& r : runs)
    if (r.latency.incomplete + r.latency.other_path > 0)
      md += fmt::format(" {}: {} messages with an unstamped trace entry and {} through another path were left out.",
                        r.name, r.latency.incomplete, r.latency.other_path);
  md += "\n\n## CPU per stage\n\n";
  md += "Each stage process's CPU time (user + system, all its threads: the transport's included) over its lifetime, "
        "from its last StageStats (`<run>/stages.csv`); 100 % is one core. The lifetime includes start-up and the wait "
        "for subscribers. Per message: CPU time over the messages on its first output (the sink: its input). RouDi "
        "and the launcher are not stages and are not counted.\n\n| run | node | lifetime s | CPU s | CPU share | "
        "messages | CPU µs per message |\n|---|---|---:|---:|---:|---:|---:|\n";
  for (const auto& r : runs) {
    double total = 0;
    for (const auto& c : r.cpu) {
      total += c.share();
      md += fmt::format("| {} | {} | {:.1f} | {:.2f} | {:.1f} % | {} | {:.1f} |\n", r.name, c.node, c.uptime_s, c.cpu_s,
                        100 * c.share(), c.messages, c.us_per_message());
    }
    md += fmt::format("| {} | **all stages** | | | **{:.1f} %** | | |\n", r.name, 100 * total);
  }
  md += "\n## Algorithmic delay (not in the figures above)\n\n";
  md += "What the graph's parameters delay a decision by, whatever the machine, in ms of signal (at pace xN it passes N "
        "times faster on the wall clock):\n\n| node | what | ms | how |\n|---|---|---:|---|\n";
  for (const auto& d : delays)
    md += fmt::format("| {} | {} | {:.2f} | {}{} |\n", d.node, d.what, d.ms, d.detail,
                      d.on_path ? "" : " — not on the path to the sink, not counted");
  md += fmt::format("| | **total** | **{:.2f}** | |\n", total_ms(delays));
  if (o.stress) {
    md += "\n## Under load\n\nThe `stress` columns above are the same graph and recording, run again while " +
          runs.back().stress_note + ". Ratios are stress / normal.\n";
  }
  md += "\nFiles: results.csv (every series), runs.csv, cpu.csv, delay.csv, cdf.svg, machine.txt; <run>/records.csv and "
        "<run>/stages.csv are what the sink recorded.\n";
  std::ofstream(out + "/results.md") << md;
  fmt::print("{}\nresults: {}\n", md, out);

  for (const auto& r : runs) {
    if (r.latency.messages == 0)
      throw Error(Exit::software, "the {} run delivered no message with a complete trace to the sink; see {}", r.name, work);
    if (r.latency.sum_mismatches > 0)
      throw Error(Exit::software, "the {} run: {} messages whose stages and hops do not add up to end to end", r.name,
                  r.latency.sum_mismatches);
  }
  return 0;
}

}  // namespace myoflow::tool
