#pragma once
// `myoflow bench latency <graph>`: runs a graph on a recording with a bench sink at its end and
// reports, from the traces the data carries, per stage (compute) and per hop (transport) and end
// to end: count, p50, p90, p99, p99.9, max; throughput; drops and gaps; and apart from them the
// algorithmic delay (eval/algorithmic_delay.hpp). With --stress it runs the graph a second time while
// an adaptation trains in another process at lower priority, and sets the two runs side by side.
//
// What it writes into the results folder (docs/benchmarks.md):
//   results.csv   a line per run and series (sink/latency_stats.hpp results_csv)
//   runs.csv      a line per run: messages, throughput, what was lost, whether the sums hold
//   delay.csv     the algorithmic delay, a line per term
//   results.md    all of it, readable, with the command and the machine
//   cdf.svg       latency CDF per stage and per hop, log-x in µs (stress dashed)
//   machine.txt   lscpu, uname, memory, the commit, the exact command
//   <run>/records.csv, <run>/stages.csv   what the sink recorded (sink/trace_recorder.hpp)

#include <string>
#include <vector>

namespace myoflow::tool {

struct BenchLatencyOptions {
  std::string graph;                    // graph file with a sink node
  std::vector<std::string> overrides;   // node.key=value, as for launch
  double duration_s = 0;                // seconds of signal to play; 0 = the whole source
  std::string rate;                     // "" = the graph's pace; N or xN, realtime, fast
  bool stress = false;
  std::string sink;                     // the sink node; "" = the graph's only sink
  std::string out_dir = "results/latency";
  std::string work_dir;                 // the nodes' logs; "" = a fresh folder under /tmp
  double timeout_s = 0;                 // per run; 0 = no limit
  int stress_nice = 10;                 // as the adapt stage's training thread
  std::string stress_source = "bundled:?split=train";  // labelled data of the training under load
  std::string stress_target = "bundled:?split=test";   // the session it adapts to
  std::string stress_method = "scadann";
  // An infer node whose model_file does not exist gets an LDA calibrated on this labelled source,
  // with the features its graph computes, written to that model_file; "" = refuse instead.
  std::string calibrate = "bundled:?split=train";
  std::string command_line;             // how this run was asked for, for the report
};
int run_bench_latency(const BenchLatencyOptions& o);

}  // namespace myoflow::tool
