#pragma once
// The subcommands of the `myoflow` tool, one file each.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "myoflow/eval/data.hpp"
#include "myoflow/eval/extract.hpp"
#include "myoflow/eval/protocols.hpp"
#include "myoflow/pipeline/graph.hpp"

namespace myoflow::tool {

// The harness's data and protocol types, under the names the commands use.
using eval::DataSpec;
using eval::LoadedData;
using eval::load_data;
using eval::load_sets;
using eval::with_classes;
using eval::spec_from_model;
using eval::labelled_only;
using eval::make_network;
using eval::as_matrix;
using eval::lda_accuracy;

/// A folder for logs: `requested` (created), or a new /tmp/<prefix>-XXXXXX.
std::string make_work_dir(const std::string& requested, const char* prefix);
/// What each node of a launched graph wrote on stdout (the sink's report), then where the logs are.
void print_node_outputs(const pipeline::Graph& g, const std::string& work_dir);

struct DemoOptions {
  bool cross_day = false;    // the bundled Kanoga days instead of the 3DC participant's two blocks
  std::string train_source;  // calibration, the labelled session; "" = the profile's
  std::string source;        // the unlabelled session(s); "" = the profile's
  std::string method = "scadann-bn";  // "off": no relabel, no adapt, the start model serves throughout
  std::string policy;              // adapt.policy; "" = every:60 (3DC), session (cross-day)
  int epochs = 0;                  // adapt.max_epochs; 0 = 5 (3DC), 30 (cross-day)
  std::string transport = "iox";   // of every edge
  std::string live_sched = "fifo";  // sched.policy of every stage but adapt: fifo or inherit
  std::string pace;                // ingest.pace; "" = x10 (3DC), x4 (cross-day)
  bool no_session_ids = false;     // ingest.session_ids=none: adapt must detect each new donning
  std::vector<std::string> adapt_params;  // more adapt parameters, key=value, after the profile's
  std::uint64_t seed = 1;          // of the calibration training (train --seed) and of adapt (adapt.seed)
  double timeout_s = 600;
  std::string work_dir;  // logs; "" = a fresh folder under /tmp
  std::string web;       // the web monitor's ADDR:PORT; "" = none
  std::string web_token;
};
int run_demo(const DemoOptions& o);
/// The demo's calibration and graph in `dir`, without the comparison; print: the live view and
/// each node's report. Returns the launcher's exit code.
int run_live_graph(const DemoOptions& o, const std::string& dir, bool print);

/// Served against static predictions of one run, window for window, scored with the stream's labels.
struct LiveScore {
  std::uint64_t windows = 0, labelled = 0, served_right = 0, static_right = 0;
  void add(std::int32_t label, std::int32_t served, std::int32_t fixed);
  double served_percent() const { return labelled ? 100.0 * static_cast<double>(served_right) / static_cast<double>(labelled) : 0.0; }
  double static_percent() const { return labelled ? 100.0 * static_cast<double>(static_right) / static_cast<double>(labelled) : 0.0; }
};
struct LiveScores {
  std::map<std::int64_t, std::map<std::int64_t, LiveScore>> by_version;  // session -> version -> score
  std::map<std::int64_t, LiveScore> by_session;
  std::map<std::int64_t, LiveScore> by_session_tail;  // a session's windows after its first tail_from[session]
  // A session's windows in bins of bin_windows from its first (bin k: windows k*b .. (k+1)*b - 1).
  std::map<std::int64_t, std::vector<LiveScore>> by_session_bin;
  LiveScore all;
  std::uint64_t unmatched = 0, served_windows = 0, static_windows = 0;
};
/// Reads <dir>/served/predictions.npy and <dir>/static/predictions.npy (the sinks' dumps).
/// tail_from: per session, how many of its first windows come before its tail (by_session_tail).
/// bin_windows > 0: also scores each session in bins of that many windows (by_session_bin).
LiveScores score_live_run(const std::string& dir, const std::map<std::int64_t, std::int64_t>& tail_from = {},
                          std::int64_t bin_windows = 0);

struct BenchTransportOptions {
  int count = 2000;
  int warmup = 100;
  double rate_hz = 1000;
  std::string sizes = "2k,64k,1m";
  std::string paths = "iox,dds-shm,dds-udp";
  bool raw = true;  // also the raw iceoryx and Cyclone peers beside iox and dds-shm
  int rounds = 3;   // every case this many times, ours and raw taking turns
  std::string out_dir = "results/transport";
  std::string command_line;  // how this run was asked for, for machine.txt
};
int run_bench_transport(const BenchTransportOptions& o);

int run_features_list(const std::vector<std::string>& plugins);
struct FeaturesCheckOptions {
  std::string set;
  std::vector<std::string> plugins;
  std::vector<std::string> options;  // key=value parameters of the set
  std::string windows;               // .npy (windows, channels, samples)
  std::string expected;              // .npy (windows, ...) of the set's values
  double rate_hz = 1000;
  double rtol = 1e-9;
  double atol = 0;
};
int run_features_check(const FeaturesCheckOptions& o);

using eval::ExtractOptions;
using eval::Extracted;
/// `myoflow extract`: eval::extract, written into out_dir as <set>.npy, labels.npy, windows.npy.
int run_extract(const ExtractOptions& o, const std::string& out_dir);

/// What a model file says about the data it reads (model_file.hpp ModelMeta).
struct ModelCommonOptions {
  std::string feature_set = "tsd";
  std::string filter = "streaming";
  double window_ms = 150, hop_ms = 50, sample_rate_hz = 1000;
  std::uint32_t n_channels = 10;
  std::vector<std::string> class_names;  // default "0".."K-1"
  std::string training_data;
  std::uint64_t version = 1;
};
int run_model_info(const std::string& path);
struct ModelImportOptions {
  std::string state_dict;  // folder: one .npy per state_dict key
  std::string architecture = "tsd-dnn";
  std::size_t n_classes = 11, n_inputs = 385;
  std::string out;
  ModelCommonOptions common;
};
int run_model_import(const ModelImportOptions& o);
struct FitLdaOptions {
  std::string features, labels, out;
  ModelCommonOptions common;
};
int run_fit_lda(const FitLdaOptions& o);
struct PredictOptions {
  std::string model, features, out, labels;
};
int run_predict(const PredictOptions& o);
struct ModelPublishOptions {
  std::string file, topic = "model", transport = "iox";
  double wait_s = 10;
  bool corrupt = false;  // flip a byte after the CRC: what a receiver must reject (tests)
};
int run_model_publish(const ModelPublishOptions& o);

/// `myoflow relabel`: pseudo-labels of a softmax .npy (docs/relabel.md). Lengths in seconds.
struct RelabelOptions {
  std::string probs;                 // .npy (windows, classes), float32 or float64
  std::string out;                   // int32 .npy (windows,), -1 = removed
  std::string method = "heuristic";  // heuristic | mv
  bool look_back = false;            // heuristic: entropy look-back on kept transitions
  double threshold = 0.65;           // heuristic: theta (0.85 for 7 classes)
  double window_s = 1.5, max_unstable_s = 2.0, look_back_s = 0.5, hop_s = 0.05;
  double mv_half_window_s = 1.0;     // MV: 20 segments before, 19 after at 50 ms
  std::string offsets;               // int64 .npy of sequence boundaries {0, ..., windows}; "" = one sequence
  std::string labels;                // true labels .npy: print the pseudo-label accuracy
  bool per_recording = false;        // cut at every change of --labels (the training-session protocol)
};
int run_relabel(const RelabelOptions& o);


/// Options every training command shares (0 / empty: the method's reference value).
struct TrainCommonOptions {
  double lr = 0;
  std::size_t batch = 0;
  int max_epochs = 0;
  int patience = 0;
  std::uint64_t seed = 1;
  int threads = 2;     // of the networks' matrix products (1 or 2; results are the same)
  std::string log;     // JSON lines, one per epoch
  bool quiet = false;  // no progress lines
};
struct TrainOptions {
  DataSpec data;
  std::string arch = "tsd-dnn";  // convnet | tsd-dnn | lda
  std::string init;              // a model to start from (recalibration)
  std::vector<std::int32_t> classes;
  double validation = 0.1;
  std::string training_data, out;
  TrainCommonOptions common;
};
int run_train(const TrainOptions& o);
struct AdaptOptions {
  std::string model, source, target, method = "scadann", out;
  std::string scope = "session";   // session | recording
  double threshold = 0.65;         // scadann heuristic
  bool no_look_back = false;
  bool heuristic_given = false;    // --threshold or --no-look-back on the command line
  bool reference_steps = false;    // the authors' two optimiser steps per iteration
  std::vector<std::string> replay; // scadann: earlier sessions, pseudo-labelled (extract folders)
  std::string pseudo_out;          // .npy: the pseudo-labels made (gesture ids, -1 dropped)
  TrainCommonOptions common;
};
int run_adapt(const AdaptOptions& o);

using EvaluateOptions = eval::ProtocolOptions;
/// The protocols run_evaluate knows.
const std::vector<std::string>& protocol_names();
int run_evaluate(const EvaluateOptions& o);

}  // namespace myoflow::tool
