// One SCADANN adaptation of one session, timed, for the TSD DNN and the ConvNet, side by side in
// one run with the same computation in PyTorch (bench/adapt/torch_scadann.py, protocol
// "scadann-session" in its docstring): DANN for a fixed number of epochs (two steps per iteration,
// the authors' weights), pseudo-labels through the stability heuristic with look-back, then step 3
// for a fixed number of epochs. Same data, same batch sizes, same epoch counts on both sides.
// Beside the session, timed on its own: supervised training of a fresh network on the labelled
// source for --epochs-supervised epochs (batch 128; 0 leaves it out).
//
//   build/bin/myoflow-bench-adapt --source <extract folder> --target <extract folder>
//       [--epochs-dann 20] [--epochs-step3 20] [--epochs-supervised 20] [--archs tsd-dnn,convnet] [--threads 1,2]
//       [--rounds 3] [--no-torch] [--csv FILE]
// --rounds repeats both sides, in turn (ours, PyTorch; then PyTorch, ours; ...), so that each
// round's ratio compares neighbouring measurements; `myoflow bench adapt` reports the median.
// --csv writes every row (arch,round,impl,threads,dann_s,relabel_s,step3_s,total_s,kept,blas,supervised_s) for
// `myoflow bench adapt`;
// blas is the BLAS the PyTorch peer ran on ("own" for ours). On the reference BLAS no ratio is printed.
//
// The folders are `myoflow extract --features tsd,spectrogram` outputs (labels.npy of the source
// is read; the target's labels are not).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "myoflow/adapt/extracted.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/threads.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/text.hpp"

using namespace myoflow;

namespace {

struct Options {
  std::string source, target;
  int epochs_dann = 20, epochs_step3 = 20, epochs_supervised = 20;
  std::vector<std::string> archs = {"tsd-dnn", "convnet"};
  std::string threads = "1,2";
  int rounds = 3;
  bool torch = true;
  std::string csv;
};

struct Timing {
  double dann_s = 0, relabel_s = 0, step3_s = 0;
  double supervised_s = 0;  // not part of total(): a run of its own
  std::size_t kept = 0;
  double total() const { return dann_s + relabel_s + step3_s; }
};

std::unique_ptr<model::Network> fresh_network(const std::string& arch, std::size_t n_inputs) {
  if (arch == "tsd-dnn") {
    model::TsdDnnConfig c;
    c.n_inputs = n_inputs;
    return std::make_unique<model::TsdDnn>(c);
  }
  return std::make_unique<model::SpectrogramConvNet>(model::ConvNetConfig{});
}

Timing run_ours(const std::string& arch, const adapt::Dataset& source, const adapt::Examples& target,
                const Options& o) {
  const auto clock = [] { return std::chrono::steady_clock::now(); };
  const auto secs = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  Timing t;
  if (o.epochs_supervised > 0) {
    auto sup = fresh_network(arch, source.example_size);
    adapt::FitConfig fc = adapt::fit_config(128);
    fc.max_epochs = o.epochs_supervised;
    fc.patience = o.epochs_supervised + 1;
    const auto s0 = clock();
    adapt::train_supervised(*sup, source, fc);
    t.supervised_s = secs(s0, clock());
  }
  auto net = fresh_network(arch, source.example_size);
  // Fixed epoch counts: early stopping never triggers (patience above the epoch count).
  adapt::DannConfig dc;
  dc.fit = adapt::fit_config(128);
  dc.fit.max_epochs = o.epochs_dann;
  dc.fit.patience = o.epochs_dann + 1;
  dc.reference_steps = true;
  auto t0 = clock();
  const adapt::FitResult rd = adapt::dann(*net, source, target, dc);
  auto t1 = clock();
  t.dann_s = secs(t0, t1);
  const std::vector<std::int32_t> pseudo =
      adapt::stability_pseudo_labels(*net, target, adapt::with_look_back(), adapt::Scope::session);
  const adapt::Dataset kept = adapt::kept(target, pseudo);
  auto t2 = clock();
  t.relabel_s = secs(t1, t2);
  t.kept = kept.size();
  adapt::ScadannConfig sc;
  sc.fit = adapt::fit_config(64, 0.2);
  sc.fit.max_epochs = o.epochs_step3;
  sc.fit.patience = o.epochs_step3 + 1;
  sc.reference_steps = true;
  if (rd.best_epoch >= 0) sc.fit.resume = std::make_shared<model::AdamState>(rd.optimizer);
  if (kept.size() >= 4) adapt::scadann_step3(*net, source, kept, {}, sc);
  auto t3 = clock();
  t.step3_s = secs(t2, t3);
  return t;
}

// One PyTorch side: the script at every thread count of o.threads, one CSV row per thread count.
// The PyTorch side is the peer as its users run it: the BLAS and oneDNN it used are printed.
void run_torch(const std::string& arch, const std::string& set, int round, const Options& o, std::string& csv) {
  runtime::ChildProcess::Options po;
  // Beside the CSV when there is one (a results folder keeps what PyTorch printed).
  po.stdout_path = o.csv.empty() ? fmt::format("/tmp/myoflow-bench-adapt-torch-{}-round{}.out", arch, round)
                                 : (std::filesystem::path(o.csv).parent_path() /
                                    fmt::format("torch-{}-round{}.out", arch, round)).string();
  po.env = {{"LD_LIBRARY_PATH", "/usr/lib/x86_64-linux-gnu/openblas-pthread"}};
  const std::string script = std::string(MYOFLOW_SOURCE_DIR) + "/bench/adapt/torch_scadann.py";
  auto p = runtime::ChildProcess::spawn(
      {"/usr/bin/python3", script, "--source-x", o.source + "/" + set + ".npy", "--source-y", o.source + "/labels.npy",
       "--target-x", o.target + "/" + set + ".npy", "--arch", arch, "--epochs-dann", std::to_string(o.epochs_dann),
       "--epochs-step3", std::to_string(o.epochs_step3), "--epochs-supervised", std::to_string(o.epochs_supervised),
       "--threads", o.threads},
      po);
  const auto code = p.wait(7200);
  if (!code || *code != 0) {
    fmt::print("  PyTorch side did not run (is python3-torch installed?); see {}\n", po.stdout_path);
    return;
  }
  std::stringstream ss(runtime::read_file(po.stdout_path));
  for (std::string line; std::getline(ss, line);) {
    // One flat JSON object per line; pick the numbers by key.
    const auto num = [&](const std::string& key) {
      const auto at = line.find("\"" + key + "\":");
      return at == std::string::npos ? -1.0 : std::stod(line.substr(at + key.size() + 3));
    };
    if (num("total_s") < 0) continue;
    const auto text = [&](const std::string& key) {
      auto at = line.find("\"" + key + "\":");
      if (at == std::string::npos || (at = line.find('"', at + key.size() + 3)) == std::string::npos) return std::string("?");
      return line.substr(at + 1, line.find('"', at + 1) - at - 1);
    };
    const std::string impl = "pytorch " + text("torch");
    // On Debian's reference BLAS (no OpenBLAS installed) its linear layers are several times
    // slower, and a ratio against that would flatter us: `myoflow bench adapt` prints none.
    const std::string blas = text("blas");
    const bool onednn = line.find("\"mkldnn\": true") != std::string::npos;
    fmt::print("{:<9} {:>5} {:<16} {:>8} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>7} {:>12.2f}   BLAS {}{} (built for {}), "
               "oneDNN {} ({})\n",
               arch, round, impl, static_cast<int>(num("threads")), num("dann_s"), num("relabel_s"), num("step3_s"),
               num("total_s"), static_cast<long>(num("kept")), num("supervised_s"), blas,
               blas == "reference-blas" ? " (no ratio: apt-get install libopenblas0-pthread)" : "",
               text("build_blas"), onednn ? "on" : "off", text("build_onednn"));
    csv += fmt::format("{},{},{},{},{:.3f},{:.3f},{:.3f},{:.3f},{},{},{:.3f}\n", arch, round, impl,
                       static_cast<int>(num("threads")), num("dann_s"), num("relabel_s"), num("step3_s"), num("total_s"),
                       static_cast<long>(num("kept")), blas, num("supervised_s"));
  }
  std::fflush(stdout);
}

void run_ours_all(const std::string& arch, const adapt::Dataset& source, const adapt::Examples& target, int round,
                  const Options& o, std::string& csv) {
  // At each thread count (the results are bit-identical; model/threads.hpp).
  for (const auto& th : runtime::split_list(o.threads)) {
    model::set_threads(std::stoi(th));
    const Timing t = run_ours(arch, source, target, o);
    fmt::print("{:<9} {:>5} {:<16} {:>8} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>7} {:>12.2f}\n", arch, round, "myoflow",
               model::threads(), t.dann_s, t.relabel_s, t.step3_s, t.total(), t.kept, t.supervised_s);
    csv += fmt::format("{},{},myoflow,{},{:.3f},{:.3f},{:.3f},{:.3f},{},own,{:.3f}\n", arch, round, model::threads(),
                       t.dann_s, t.relabel_s, t.step3_s, t.total(), t.kept, t.supervised_s);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--source") o.source = next();
    else if (a == "--target") o.target = next();
    else if (a == "--epochs-dann") o.epochs_dann = std::stoi(next());
    else if (a == "--epochs-step3") o.epochs_step3 = std::stoi(next());
    else if (a == "--epochs-supervised") o.epochs_supervised = std::stoi(next());
    else if (a == "--archs") o.archs = runtime::split_list(next());
    else if (a == "--threads") o.threads = next();
    else if (a == "--rounds") o.rounds = std::stoi(next());
    else if (a == "--no-torch") o.torch = false;
    else if (a == "--csv") o.csv = next();
    else {
      fmt::print(stderr, "usage: {} --source DIR --target DIR [--epochs-dann N] [--epochs-step3 N] [--epochs-supervised N] "
                 "[--archs a,b] [--threads 1,2] [--rounds N] [--no-torch] [--csv FILE]\n", argv[0]);
      return 64;
    }
  }
  try {
    if (o.source.empty() || o.target.empty()) throw Error(Exit::usage, "--source and --target are required");
    if (o.rounds < 1) throw Error(Exit::usage, "--rounds {}: give at least 1", o.rounds);
    std::string csv = "arch,round,impl,threads,dann_s,relabel_s,step3_s,total_s,kept,blas,supervised_s\n";
    fmt::print("SCADANN, one session: DANN {} epochs (batch 128), heuristic with look-back, step 3 {} epochs (batch 64); "
               "apart, supervised training {} epochs (batch 128); {} round(s), the sides in turn\n",
               o.epochs_dann, o.epochs_step3, o.epochs_supervised, o.rounds);
    fmt::print("{:<9} {:>5} {:<16} {:>8} {:>9} {:>9} {:>9} {:>9} {:>7} {:>12}\n", "arch", "round", "impl", "threads",
               "dann s", "relabel s", "step3 s", "total s", "kept", "supervised s");
    for (const auto& arch : o.archs) {
      const std::string set = arch == "tsd-dnn" ? "tsd" : "spectrogram";
      // The 3DC gesture ids 0..10 are the class indices.
      const adapt::Dataset source = adapt::read_extracted(o.source, set).data;
      const adapt::Examples target = adapt::read_extracted(o.target, set).data;
      // The sides take turns, and the order flips every round (ours first, then PyTorch first):
      // this host's speed drifts by up to 2x within minutes, and a drift then lands on both sides
      // of a round instead of on one side of the run.
      for (int round = 1; round <= o.rounds; ++round) {
        const bool ours_first = round % 2 == 1;
        if (ours_first) run_ours_all(arch, source, target, round, o, csv);
        if (o.torch) run_torch(arch, set, round, o, csv);
        if (!ours_first) run_ours_all(arch, source, target, round, o, csv);
      }
    }
    if (!o.csv.empty()) std::ofstream(o.csv) << csv;
  } catch (const Error& e) {
    fmt::print(stderr, "myoflow-bench-adapt: {}\n", e.what());
    return static_cast<int>(e.code());
  }
  return 0;
}
