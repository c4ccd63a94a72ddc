#pragma once
// `myoflow bench compute | inference | adapt`: each runs its micro-benchmark executable
// (bench/compute, bench/inference, bench/adapt), then turns what it measured into a results
// folder like the other benchmarks': results.csv, results.md (with the command and the machine),
// an SVG bar chart and machine.txt (docs/benchmarks.md). --quick is the seconds-long mode CI runs
// on the bundled recording; the defaults are the full mode whose figures bench/results/ holds.

#include <string>

namespace myoflow::tool {

struct BenchComputeOptions {
  bool quick = false;            // one repetition of 5 ms per benchmark
  int repetitions = 5;           // the median over these is reported, with their spread
  double min_time_s = 0.2;       // per repetition
  std::string filter;            // a Google Benchmark --benchmark_filter regex; "" = all
  std::string out_dir = "results/compute";
  std::string command_line;
};
int run_bench_compute(const BenchComputeOptions& o);

struct BenchInferenceOptions {
  bool quick = false;  // 300 windows, no PyTorch
  int count = 20000;   // windows timed per network
  int torch_count = 3000;
  bool torch = true;   // PyTorch beside it (python3-torch), if installed
  std::string out_dir = "results/inference";
  std::string command_line;
};
int run_bench_inference(const BenchInferenceOptions& o);

struct BenchAdaptOptions {
  bool quick = false;   // one epoch each, the TSD DNN only, one thread, no PyTorch, a cycle of each block
  std::string source;   // extract folder (labelled); "" = the bundled recording's train block
  std::string target;   // extract folder (labels unread); "" = the bundled recording's test block
  int epochs_dann = 23, epochs_step3 = 44;
  int epochs_supervised = 20;  // a supervised training of a fresh network, timed apart; 0 = none
  std::string archs = "tsd-dnn,convnet";
  std::string threads = "1,2";
  int rounds = 3;       // both sides in turn, the order flipped every round; medians reported
  bool torch = true;
  std::string out_dir = "results/adapt";
  std::string work_dir;  // extracts and logs; "" = a fresh folder under /tmp
  std::string command_line;
};
int run_bench_adapt(const BenchAdaptOptions& o);

}  // namespace myoflow::tool
