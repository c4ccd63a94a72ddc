// `myoflow bench compute | inference | adapt`: see bench_micro.hpp. The executables measure;
// this file only runs them and lays out what they wrote, so a figure in results.md is always one
// of results.csv's.

#include "bench_micro.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "bench_report.hpp"
#include "commands.hpp"
#include "myoflow/runtime/csv.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/plot/bars.hpp"

namespace myoflow::tool {
using namespace runtime;

namespace {

using Row = std::map<std::string, std::string>;

// The rows of a CSV (runtime/csv.hpp; Google Benchmark's header starts with "name,"), by column.
std::vector<Row> read_csv(const std::string& path, const std::string& header_start = "") {
  const runtime::CsvTable t = runtime::read_csv(path, header_start);
  std::vector<Row> rows;
  for (const auto& f : t.rows) {
    Row r;
    for (std::size_t i = 0; i < t.columns.size(); ++i) r[t.columns[i]] = f[i];
    rows.push_back(std::move(r));
  }
  return rows;
}

double number(const Row& r, const std::string& key) {
  const auto it = r.find(key);
  if (it == r.end() || it->second.empty()) return 0;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    return 0;
  }
}

std::string field(const Row& r, const std::string& key) {
  const auto it = r.find(key);
  return it == r.end() ? std::string() : it->second;
}

// A chart row's name: "<network>, <implementation>, <n> thread(s)".
std::string case_label(const Row& r, const std::string& network_column) {
  return fmt::format("{}, {}, {} thread{}", field(r, network_column), field(r, "impl"), field(r, "threads"),
                     field(r, "threads") == "1" ? "" : "s");
}

// Runs one benchmark executable of this build; its stdout goes to <dir>/console.txt and is echoed.
std::string run_executable(const std::string& name, std::vector<std::string> args, const std::string& dir,
                           double timeout_s) {
  const std::string exe = executable_dir() + "/" + name;
  if (!std::filesystem::exists(exe))
    throw Error(Exit::unavailable, "{} is not built: configure with -DMYOFLOW_BUILD_BENCH=ON and build it", exe);
  args.insert(args.begin(), exe);
  ChildProcess::Options po;
  po.stdout_path = dir + "/console.txt";
  po.stderr_path = dir + "/stderr.log";
  auto p = ChildProcess::spawn(args, po);
  const auto code = p.wait(timeout_s);
  if (!code) p.stop(5);
  if (!code || *code != 0)
    throw Error(Exit::software, "{} failed ({}); its output: {}, {}", name,
                code ? fmt::format("exit {}", *code) : "timed out", po.stdout_path, po.stderr_path);
  const std::string console = read_file(po.stdout_path);
  fmt::print("{}", console);
  return console;
}

// machine.txt, the chart, and results.md: the body under a heading with the command and the machine.
void finish(const std::string& dir, const std::string& title, const std::string& command, std::string body,
            const std::string& svg_name, const std::string& svg) {
  std::string cpu_line;
  std::ofstream(dir + "/machine.txt") << machine_summary(command, cpu_line);
  std::ofstream(dir + "/" + svg_name) << svg;
  const std::string md = fmt::format("# {}\n\nCommand: `{}`  \nMachine: {} (machine.txt)\n\n{}\nFiles: results.csv, "
                                     "results.md, {}, machine.txt, console.txt (the executable's own output).\n",
                                     title, command, cpu_line, body, svg_name);
  std::ofstream(dir + "/results.md") << md;
  fmt::print("\nresults: {}/results.csv, results.md, {}, machine.txt\n", dir, svg_name);
}

}  // namespace

int run_bench_compute(const BenchComputeOptions& o) {
  const std::string dir = results_dir(o.out_dir);
  const int reps = o.quick ? 1 : std::max(1, o.repetitions);
  std::vector<std::string> args = {"--benchmark_out=" + dir + "/gbench.csv", "--benchmark_out_format=csv",
                                   fmt::format("--benchmark_min_time={}", o.quick ? 0.005 : o.min_time_s)};
  if (reps > 1) {
    args.push_back(fmt::format("--benchmark_repetitions={}", reps));
    args.push_back("--benchmark_report_aggregates_only=true");
  }
  if (!o.filter.empty()) args.push_back("--benchmark_filter=" + o.filter);
  run_executable("myoflow-bench-compute", args, dir, 3600);

  // One line per benchmark: its median over the repetitions (or the one run) and their spread.
  struct Bench {
    std::string name, label;
    double ns = 0, stddev_ns = 0, iterations = 0;
  };
  std::vector<Bench> benches;
  const auto find = [&](const std::string& name) -> Bench& {
    for (auto& b : benches)
      if (b.name == name) return b;
    return benches.emplace_back(Bench{name, "", 0, 0, 0});
  };
  const auto to_ns = [](double v, const std::string& unit) {
    return unit == "us" ? v * 1e3 : unit == "ms" ? v * 1e6 : unit == "s" ? v * 1e9 : v;
  };
  for (const auto& r : read_csv(dir + "/gbench.csv", "name,")) {
    std::string name = field(r, "name");
    if (!field(r, "error_occurred").empty() && field(r, "error_occurred") != "false")
      throw Error(Exit::software, "benchmark {} reported an error: {}", name, field(r, "error_message"));
    const double ns = to_ns(number(r, "cpu_time"), field(r, "time_unit"));
    std::string kind;
    for (const std::string suffix : {"_median", "_stddev", "_mean", "_cv"})  // the aggregates of repetitions
      if (name.size() > suffix.size() && name.ends_with(suffix)) {
        kind = suffix;
        name.resize(name.size() - suffix.size());
        break;
      }
    if (kind == "_mean" || kind == "_cv") continue;
    Bench& b = find(name);
    if (kind == "_stddev") b.stddev_ns = ns;
    else {
      b.ns = ns;
      b.iterations = number(r, "iterations");
      b.label = field(r, "label");
    }
  }
  if (benches.empty()) throw Error(Exit::software, "myoflow-bench-compute measured nothing (filter '{}')", o.filter);

  // The signal-stage targets (per call, one 10-channel window or one 10-sample block).
  const std::map<std::string, double> target_us = {
      {"BM_filter_streaming/10", 5}, {"BM_feature/spectrogram", 20}, {"BM_feature/tsd", 40}};
  std::ofstream csv(dir + "/results.csv");
  csv << "benchmark,ns_per_call,stddev_ns,repetitions,iterations,label,target_ns\n";
  std::string body = fmt::format(
      "CPU time per call (Google Benchmark): {}. One 10-channel, 150-sample window per feature set; one block of N samples x 10 channels per "
      "streaming filter call.\n\n| benchmark | µs per call | ± µs | what | target µs |\n|---|---:|---:|---|---:|\n",
      reps > 1 ? fmt::format("the median of {} repetitions of at least {} s each, ± their standard deviation", reps,
                             o.min_time_s)
               : fmt::format("one run of at least {} s", o.quick ? 0.005 : o.min_time_s));
  std::vector<plot::BarRow> bars;
  for (const auto& b : benches) {
    const auto t = target_us.find(b.name);
    csv << fmt::format("{},{:.1f},{:.1f},{},{:.0f},\"{}\",{}\n", b.name, b.ns, b.stddev_ns, reps, b.iterations, b.label,
                       t == target_us.end() ? std::string() : fmt::format("{:.0f}", t->second * 1e3));
    body += fmt::format("| {} | {:.2f} | {} | {} | {} |\n", b.name, b.ns / 1e3,
                        reps > 1 ? fmt::format("{:.2f}", b.stddev_ns / 1e3) : std::string(), b.label,
                        t == target_us.end() ? std::string()
                                             : fmt::format("≤ {:.0f} ({})", t->second,
                                                           b.ns / 1e3 <= t->second ? "met" : "missed"));
    bars.push_back({b.name, {b.ns / 1e3}});
  }
  finish(dir, "Compute micro-benchmarks", o.command_line, body, "compute.svg",
         plot::bar_svg("CPU time per call (median)", {"per call"}, bars));
  return 0;
}

int run_bench_inference(const BenchInferenceOptions& o) {
  const std::string dir = results_dir(o.out_dir);
  const int count = o.quick ? 300 : o.count;
  std::vector<std::string> args = {"--count", std::to_string(count), "--torch-count", std::to_string(o.torch_count),
                                   "--csv", dir + "/results.csv"};
  if (o.quick || !o.torch) args.push_back("--no-torch");
  run_executable("myoflow-bench-inference", args, dir, 3600);
  const auto rows = read_csv(dir + "/results.csv");
  std::map<std::string, double> ours_p50;
  for (const auto& r : rows)
    if (field(r, "impl") == "myoflow" && field(r, "batch") == "1") ours_p50[field(r, "model")] = number(r, "p50_us");
  std::string body =
      "Eval-mode inference, one window per call (batch 1), preallocated, one thread; the batched TSD DNN as "
      "throughput. PyTorch rows (if python3-torch is installed) are the same architectures under torch.no_grad in the "
      "same run; ratio = PyTorch p50 / myoflow p50.\n\n"
      "| model | implementation | threads | batch | windows | p50 µs | p99 µs | max µs | windows/s | ratio |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::vector<plot::BarRow> bars;
  for (const auto& r : rows) {
    const bool batched = field(r, "batch") != "1";
    const bool torch = field(r, "impl").rfind("pytorch", 0) == 0;
    const auto ours = ours_p50.find(field(r, "model"));
    body += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {:.0f} | {} |\n", field(r, "model"), field(r, "impl"),
                        field(r, "threads"), field(r, "batch"), field(r, "count"), field(r, "p50_us"), field(r, "p99_us"),
                        field(r, "max_us"), number(r, "windows_per_s"),
                        torch && ours != ours_p50.end() && ours->second > 0
                            ? fmt::format("{:.1f}x", number(r, "p50_us") / ours->second)
                            : std::string());
    if (!batched)
      bars.push_back({case_label(r, "model"), {number(r, "p50_us"), number(r, "p99_us")}});
  }
  finish(dir, "Inference, one window per call", o.command_line, body, "inference.svg",
         plot::bar_svg("Inference latency per window (batch 1)", {"p50", "p99"}, bars));
  return 0;
}

int run_bench_adapt(const BenchAdaptOptions& o) {
  const std::string dir = results_dir(o.out_dir);
  const std::string work = make_work_dir(o.work_dir, "myoflow-bench-adapt");
  std::string source = o.source, target = o.target;
  // Without folders: the bundled participant's blocks (in --quick, their first cycle only).
  const std::string cycles = o.quick ? "&cycles=0" : "";
  for (auto [folder, split] : {std::pair{&source, "train"}, std::pair{&target, "test"}}) {
    if (!folder->empty()) continue;
    ExtractOptions ex;
    ex.source = std::string("bundled:?split=") + split + cycles;
    ex.sets = o.quick ? std::vector<std::string>{"tsd"} : std::vector<std::string>{"tsd", "spectrogram"};
    ex.filter = "reference";
    *folder = work + "/" + split;
    run_extract(ex, *folder);
  }
  std::vector<std::string> args = {"--source",       source,
                                   "--target",       target,
                                   "--epochs-dann",  std::to_string(o.quick ? 1 : o.epochs_dann),
                                   "--epochs-step3", std::to_string(o.quick ? 1 : o.epochs_step3),
                                   "--epochs-supervised", std::to_string(o.quick ? 1 : o.epochs_supervised),
                                   "--archs",        o.quick ? std::string("tsd-dnn") : o.archs,
                                   "--threads",      o.quick ? std::string("1") : o.threads,
                                   "--csv",          dir + "/results.csv"};
  if (o.quick || !o.torch) args.push_back("--no-torch");
  args.insert(args.end(), {"--rounds", std::to_string(o.quick ? 1 : o.rounds)});
  run_executable("myoflow-bench-adapt", args, dir, 4 * 3600);
  const auto rows = read_csv(dir + "/results.csv");
  const int epochs_sup = o.quick ? 1 : o.epochs_supervised;
  const double epochs_dann = o.quick ? 1 : o.epochs_dann, epochs_step3 = o.quick ? 1 : o.epochs_step3;
  const auto ours = [](const Row& r) { return field(r, "impl") == "myoflow"; };
  // A peer on the reference BLAS is not the one its users run: no ratio against it.
  const auto fair = [](const Row& r) { return field(r, "blas") != "reference-blas"; };

  // Per case (network, implementation, threads), in the order of the run: its rounds.
  std::vector<std::vector<const Row*>> cases;
  for (const auto& r : rows) {
    auto it = std::find_if(cases.begin(), cases.end(), [&](const auto& c) {
      return field(*c[0], "arch") == field(r, "arch") && field(*c[0], "impl") == field(r, "impl") &&
             field(*c[0], "threads") == field(r, "threads");
    });
    if (it == cases.end()) cases.push_back({&r});
    else it->push_back(&r);
  }
  const auto case_median = [&](const std::vector<const Row*>& c, const std::string& key) {
    std::vector<double> v;
    for (const Row* r : c) v.push_back(number(*r, key));
    return median(v);
  };
  std::string body = fmt::format(
      "One SCADANN adaptation of one session: DANN for {} epochs (batch 128, the authors' two steps per iteration), the "
      "stability heuristic with look-back, step 3 for {} epochs (batch 64); fixed epoch counts on both sides. Source "
      "{}, target {} (its labels unread). Both sides ran {} round(s), in turn, the order flipped every round (ours "
      "first, then PyTorch first), so that a change of this host's speed lands on both sides of a round. Times are "
      "medians over the rounds; per epoch is the step's median over its fixed epoch count.\n\n"
      "| network | implementation | threads | rounds | DANN s | relabel s | step 3 s | total s | DANN s per epoch | step 3 "
      "s per epoch | pseudo-labels kept | supervised s | BLAS |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
      epochs_dann, epochs_step3, o.source.empty() ? "`bundled:?split=train" + cycles + "`" : "`" + source + "`",
      o.target.empty() ? "`bundled:?split=test" + cycles + "`" : "`" + target + "`", o.quick ? 1 : o.rounds);
  std::vector<plot::BarRow> bars;
  for (const auto& c : cases) {
    const Row& r = *c[0];
    const double dann = case_median(c, "dann_s"), step3 = case_median(c, "step3_s"), total = case_median(c, "total_s");
    body += fmt::format("| {} | {} | {} | {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.3f} | {:.3f} | {} | {:.2f} | {} |\n",
                        field(r, "arch"), field(r, "impl"), field(r, "threads"), c.size(), dann,
                        case_median(c, "relabel_s"), step3, total, dann / epochs_dann, step3 / epochs_step3,
                        field(r, "kept"), case_median(c, "supervised_s"), field(r, "blas"));
    bars.push_back({case_label(r, "arch"), {dann * 1e6, step3 * 1e6, total * 1e6}});
  }

  // Per network and round: each side's best thread count, and their ratio. The ratio of a round
  // compares measurements minutes apart; the median over rounds is the run's figure.
  std::vector<std::string> archs;
  for (const auto& r : rows)
    if (std::find(archs.begin(), archs.end(), field(r, "arch")) == archs.end()) archs.push_back(field(r, "arch"));
  std::string ratios =
      "\n## Ratio per round: PyTorch's best over myoflow's best\n\nEach side at its fastest thread count in that "
      "round. session = the SCADANN session's total; supervised = a fresh network trained on the labelled source for " +
      std::to_string(epochs_sup) + " epochs (batch 128, fixed count, the same Adam and plateau schedule), timed apart "
      "from the session.\n\n| network | round | myoflow session s | PyTorch session s | session ratio | myoflow "
      "supervised s | PyTorch supervised s | supervised ratio |\n|---|---|---:|---:|---:|---:|---:|---:|\n";
  bool any_ratio = false;
  for (const auto& arch : archs) {
    std::vector<double> session_ratios, supervised_ratios;
    std::map<int, std::array<double, 4>> best;  // round -> ours, peer (session), ours, peer (supervised)
    for (const auto& r : rows) {
      if (field(r, "arch") != arch || (!ours(r) && !fair(r))) continue;
      auto& b = best[static_cast<int>(number(r, "round"))];
      const std::size_t side = ours(r) ? 0 : 1;
      for (auto [slot, key] : {std::pair{side, "total_s"}, std::pair{side + 2, "supervised_s"}})
        b[slot] = b[slot] > 0 ? std::min(b[slot], number(r, key)) : number(r, key);
    }
    for (const auto& [round, b] : best) {
      if (b[0] <= 0 || b[1] <= 0) continue;
      const double session = b[1] / b[0], supervised = b[2] > 0 && b[3] > 0 ? b[3] / b[2] : 0;
      session_ratios.push_back(session);
      if (supervised > 0) supervised_ratios.push_back(supervised);
      ratios += fmt::format("| {} | {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {} |\n", arch, round, b[0], b[1],
                            session, b[2], b[3], supervised > 0 ? fmt::format("{:.2f}", supervised) : std::string());
    }
    if (session_ratios.empty()) continue;
    any_ratio = true;
    ratios += fmt::format("| {} | median (min–max) | | | {} | | | {} |\n", arch, median_range(session_ratios),
                          median_range(supervised_ratios));
  }
  if (any_ratio) body += ratios;
  else if (std::any_of(rows.begin(), rows.end(), [&](const Row& r) { return !ours(r) && !fair(r); }))
    body += "\nNo ratio: PyTorch ran on the reference BLAS, not the one its users run (apt-get install "
            "libopenblas0-pthread).\n";
  finish(dir, "Training and adaptation: one SCADANN session", o.command_line, body, "adapt.svg",
         plot::bar_svg("Time of one SCADANN adaptation", {"DANN", "step 3", "total"}, bars));
  if (o.work_dir.empty()) {  // the bundled extracts were ours alone
    std::error_code ec;
    std::filesystem::remove_all(work, ec);
  }
  return 0;
}

}  // namespace myoflow::tool
