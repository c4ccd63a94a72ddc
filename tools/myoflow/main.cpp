// myoflow: the command-line tool. `myoflow --help` lists what it does.

#include <CLI/CLI.hpp>

#include "bench_latency.hpp"
#include "bench_micro.hpp"
#include "bench_report.hpp"
#include "commands.hpp"
#include "record_cmd.hpp"
#include "myoflow/adapt/registry.hpp"
#include "myoflow/pipeline/check.hpp"
#include "myoflow/pipeline/launcher.hpp"
#include "myoflow/pipeline/web_monitor.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/features/pipeline.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/roudi_config.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow;

namespace {
constexpr const char* default_web = "127.0.0.1:8765";  // --web without a value
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"myoflow: real-time sEMG gesture recognition that recalibrates itself across days"};
  app.require_subcommand(1);
  log::set_source("myoflow");

  tool::DemoOptions demo;
  auto* demo_cmd = app.add_subcommand(
      "demo", "calibrate a TSD DNN on the bundled recording's train block, stream its test block unlabelled through "
              "ingest -> filter -> features -> infer -> relabel -> adapt with live model swaps, print served vs static "
              "accuracy and latency");
  demo_cmd->add_flag("--cross-day", demo.cross_day,
                     "across days: the bundled Kanoga subject, day 1 labelled, days 2 and 3 (other armband placements) "
                     "unlabelled");
  demo_cmd->add_option("--train-source", demo.train_source,
                       "labelled data the start model is trained on (default: bundled:?split=train, or Kanoga day 1)");
  demo_cmd->add_option("--source", demo.source,
                       "source URI of the ingest stage, the unlabelled session(s) (default: bundled:?split=test, or "
                       "Kanoga days 2 and 3)");
  demo_cmd->add_option("--method", demo.method, "adaptation method (one of myoflow adapt's: " + adapt::method_list() + "), or off (the start model serves throughout)")
      ->capture_default_str();
  demo_cmd->add_option("--policy", demo.policy,
                       "when adapt adapts: start:<s>,every:<s> or every:<s> (seconds of the session's data), end, command, "
                       "session (default: every:60, or start:10,every:5)");
  demo_cmd->add_option("--epochs", demo.epochs, "epochs per training phase of an adaptation (default: 5, or 30)");
  demo_cmd->add_option("--timeout", demo.timeout_s, "seconds before the graph is stopped if the stream has not ended")
      ->capture_default_str();
  demo_cmd->add_option("--transport", demo.transport, "transport of every edge: iox or dds")->capture_default_str();
  demo_cmd->add_option("--live-sched", demo.live_sched,
                       "scheduling class of every stage but adapt: fifo (SCHED_FIFO, or the normal class where that is "
                       "refused) or inherit")
      ->capture_default_str();
  demo_cmd->add_option("--pace", demo.pace, "realtime, fast or x<factor> (default: x10, or x4)");
  demo_cmd->add_option("--adapt", demo.adapt_params,
                       "an adapt stage parameter, key=value (myoflow-adapt --describe), after the demo's own; repeatable");
  demo_cmd->add_flag("--no-session-ids", demo.no_session_ids,
                     "the stream names no session (every block session 0): adapt detects each new donning itself");
  demo_cmd->add_option("--seed", demo.seed, "seed of the calibration training and of the adaptations")
      ->capture_default_str();
  demo_cmd->add_option("--work-dir", demo.work_dir, "folder for the stages' logs (default: a new one under /tmp)");
  auto* demo_web = demo_cmd->add_option("--web", demo.web, "serve the web monitor on ADDR:PORT while the graph runs "
                                                          "(default 127.0.0.1:8765; 0 as the port: any free one)")
                       ->expected(0, 1);
  demo_cmd->add_option("--web-token", demo.web_token, "the web monitor's action token (default: a fresh random one)");

  auto* roudi_cmd = app.add_subcommand("roudi-config", "print the RouDi TOML with pools sized from the schemas");
  std::string roudi_group;
  roudi_cmd->add_option("--group", roudi_group, "only this group may map the payload segment (deploy/: RouDi runs with Group=)");

  auto* bench = app.add_subcommand("bench", "benchmarks");
  bench->require_subcommand(1);
  tool::BenchTransportOptions bt;
  auto* bt_cmd = bench->add_subcommand("transport", "one-way and round-trip latency of iceoryx, DDS over shared memory and DDS over UDP loopback");
  bt_cmd->add_option("--count", bt.count, "measured messages per case")->capture_default_str();
  bt_cmd->add_option("--warmup", bt.warmup, "messages not measured, per case")->capture_default_str();
  bt_cmd->add_option("--rate", bt.rate_hz, "messages per second at most")->capture_default_str();
  bt_cmd->add_option("--sizes", bt.sizes, "payload sizes: any of 2k,64k,1m")->capture_default_str();
  bt_cmd->add_option("--paths", bt.paths, "any of iox,dds-shm,dds-udp")->capture_default_str();
  bt_cmd->add_flag("!--no-raw", bt.raw, "without the raw iceoryx and Cyclone DDS peers beside iox and dds-shm");
  bt_cmd->add_option("--rounds", bt.rounds,
                     "run every case this many times, ours and the raw peer taking turns; ratios per round and their "
                     "median")
      ->capture_default_str();
  bt_cmd->add_option("--out", bt.out_dir, "results folder")->capture_default_str();
  tool::BenchComputeOptions bc;
  auto* bc_cmd = bench->add_subcommand("compute", "filter, windower and every feature set per call (Google Benchmark)");
  bc_cmd->add_flag("--quick", bc.quick, "one 5-ms repetition per benchmark (seconds in all), as CI runs it");
  bc_cmd->add_option("--repetitions", bc.repetitions, "repetitions; their median is reported")->capture_default_str();
  bc_cmd->add_option("--min-time", bc.min_time_s, "seconds per repetition at least")->capture_default_str();
  bc_cmd->add_option("--filter", bc.filter, "only the benchmarks this regex matches (e.g. tsd)");
  bc_cmd->add_option("--out", bc.out_dir, "results folder")->capture_default_str();
  tool::BenchInferenceOptions bi;
  auto* bi_cmd = bench->add_subcommand("inference", "ConvNet, TSD DNN and LDA per window, beside PyTorch if installed");
  bi_cmd->add_flag("--quick", bi.quick, "300 windows, no PyTorch, as CI runs it");
  bi_cmd->add_option("--count", bi.count, "windows per network")->capture_default_str();
  bi_cmd->add_option("--torch-count", bi.torch_count, "windows per network on the PyTorch side")->capture_default_str();
  bi_cmd->add_flag("!--no-torch", bi.torch, "leave PyTorch out");
  bi_cmd->add_option("--out", bi.out_dir, "results folder")->capture_default_str();
  tool::BenchAdaptOptions ba;
  auto* ba_cmd = bench->add_subcommand("adapt", "one SCADANN adaptation of one session, timed, beside PyTorch if installed");
  ba_cmd->add_flag("--quick", ba.quick, "one epoch each, TSD DNN, one thread, no PyTorch, one cycle of each block");
  ba_cmd->add_option("--source", ba.source, "labelled extract folder (myoflow extract); default: the bundled train block");
  ba_cmd->add_option("--target", ba.target, "unlabelled extract folder; default: the bundled test block");
  ba_cmd->add_option("--epochs-dann", ba.epochs_dann, "DANN epochs")->capture_default_str();
  ba_cmd->add_option("--epochs-step3", ba.epochs_step3, "step-3 epochs")->capture_default_str();
  ba_cmd->add_option("--epochs-supervised", ba.epochs_supervised,
                     "epochs of a supervised training timed apart (0: none)")->capture_default_str();
  ba_cmd->add_option("--archs", ba.archs, "networks: tsd-dnn, convnet")->capture_default_str();
  ba_cmd->add_option("--threads", ba.threads, "thread counts to time")->capture_default_str();
  ba_cmd->add_option("--rounds", ba.rounds, "rounds of both sides in turn (medians reported)")
      ->check(CLI::PositiveNumber)->capture_default_str();
  ba_cmd->add_flag("!--no-torch", ba.torch, "leave PyTorch out");
  ba_cmd->add_option("--out", ba.out_dir, "results folder")->capture_default_str();
  ba_cmd->add_option("--work-dir", ba.work_dir, "folder for the extracts (default: a new one under /tmp)");
  tool::BenchLatencyOptions bl;
  auto* bl_cmd = bench->add_subcommand(
      "latency", "run a graph on a recording: per-stage, per-hop and end-to-end latency from the traces, throughput, "
                 "drops, the algorithmic delay; CSV, Markdown and an SVG CDF (docs/benchmarks.md)");
  bl_cmd->add_option("graph", bl.graph, "graph file (YAML) with a sink node")->required();
  bl_cmd->add_option("overrides", bl.overrides, "node.key=value overrides, as for launch");
  bl_cmd->add_option("--duration", bl.duration_s, "seconds of the recording to play; 0: all of it")->capture_default_str();
  bl_cmd->add_option("--rate", bl.rate, "pace: N (or xN) times real time, realtime or fast; default: the graph's");
  bl_cmd->add_flag("--stress", bl.stress, "run again while an adaptation trains (myoflow adapt, niced) and compare");
  bl_cmd->add_option("--stress-nice", bl.stress_nice, "nice increment of that adaptation")->capture_default_str();
  bl_cmd->add_option("--stress-method", bl.stress_method, "its method")->capture_default_str();
  bl_cmd->add_option("--calibrate", bl.calibrate, "labelled source to calibrate an LDA on for an infer node whose "
                                                  "model_file is missing ('' = refuse)")->capture_default_str();
  bl_cmd->add_option("--sink", bl.sink, "the sink node measured (default: the graph's only sink)");
  bl_cmd->add_option("--out", bl.out_dir, "results folder")->capture_default_str();
  bl_cmd->add_option("--work-dir", bl.work_dir, "folder for the nodes' logs (default: a new one under /tmp)");
  bl_cmd->add_option("--timeout", bl.timeout_s, "stop a run after this many seconds (0: no limit)")->capture_default_str();

  tool::ExtractOptions ex;
  std::string ex_sets = "spectrogram", ex_options;
  auto* ex_cmd = app.add_subcommand("extract", "ingest -> filter -> features offline, in one process; one .npy per feature set");
  ex_cmd->add_option("--source", ex.source, "source URI (docs/ingest.md), e.g. bundled: or 3dc:<root>?participant=1")->required();
  ex_cmd->add_option("--features", ex_sets, "feature sets, comma-separated")->capture_default_str();
  ex_cmd->add_option("--options", ex_options, "set parameters, comma-separated <set>.<key>=<value>");
  ex_cmd->add_option("--plugin", ex.plugins, "feature plug-in library to load (repeatable)");
  ex_cmd->add_option("--filter", ex.filter, "streaming (the filter stage), reference (per window, b/a) or none")->capture_default_str();
  ex_cmd->add_option("--window-ms", ex.window_ms, "window length")->capture_default_str();
  ex_cmd->add_option("--hop-ms", ex.hop_ms, "hop between windows")->capture_default_str();
  ex_cmd->add_option("--block-ms", ex.block_ms, "block length, as the ingest stage cuts")->capture_default_str();
  std::string ex_out;
  ex_cmd->add_option("--out", ex_out, "output folder")->required();

  auto* feat = app.add_subcommand("features", "feature sets: list them, check one against reference arrays");
  feat->require_subcommand(1);
  std::vector<std::string> list_plugins;
  auto* feat_list = feat->add_subcommand("list", "every registered feature set with its shape and parameters");
  feat_list->add_option("--plugin", list_plugins, "feature plug-in library to load (repeatable)");
  tool::FeaturesCheckOptions fc;
  auto* feat_check = feat->add_subcommand("check", "compare a set's output on windows.npy with expected.npy");
  feat_check->add_option("--set", fc.set, "feature set name")->required();
  feat_check->add_option("--plugin", fc.plugins, "feature plug-in library to load (repeatable)");
  feat_check->add_option("--option", fc.options, "a key=value parameter of the set (repeatable)");
  feat_check->add_option("--windows", fc.windows, ".npy of shape (windows, channels, samples)")->required();
  feat_check->add_option("--expected", fc.expected, ".npy of shape (windows, ...) with the set's values")->required();
  feat_check->add_option("--rate", fc.rate_hz, "sample rate of the windows")->capture_default_str();
  feat_check->add_option("--rtol", fc.rtol, "relative tolerance")->capture_default_str();
  feat_check->add_option("--atol", fc.atol, "absolute tolerance")->capture_default_str();

  auto add_common = [](CLI::App* c, tool::ModelCommonOptions& m) {
    c->add_option("--feature-set", m.feature_set, "feature set the model reads")->capture_default_str();
    c->add_option("--filter", m.filter, "filter mode of those features: streaming, reference, none")->capture_default_str();
    c->add_option("--window-ms", m.window_ms, "window length")->capture_default_str();
    c->add_option("--hop-ms", m.hop_ms, "hop")->capture_default_str();
    c->add_option("--channels", m.n_channels, "channels")->capture_default_str();
    c->add_option("--rate", m.sample_rate_hz, "sample rate")->capture_default_str();
    c->add_option("--class-name", m.class_names, "class names in class order (repeatable)");
    c->add_option("--training-data", m.training_data, "what the model was trained on");
    c->add_option("--version", m.version, "model version")->capture_default_str();
  };
  auto* model_cmd = app.add_subcommand("model", "model files: show, import a PyTorch state_dict, fit an LDA");
  model_cmd->require_subcommand(1);
  std::string info_path;
  auto* model_info = model_cmd->add_subcommand("info", "architecture, parameter count and provenance of a model file");
  model_info->add_option("file", info_path, "model file")->required();
  tool::ModelImportOptions mi;
  auto* model_import = model_cmd->add_subcommand("import", "a PyTorch state_dict (one .npy per key) into a model file");
  model_import->add_option("--state-dict", mi.state_dict, "folder of <key>.npy")->required();
  model_import->add_option("--architecture", mi.architecture, "tsd-dnn or spectrogram-convnet")->capture_default_str();
  model_import->add_option("--classes", mi.n_classes, "number of classes")->capture_default_str();
  model_import->add_option("--inputs", mi.n_inputs, "TSD DNN input length")->capture_default_str();
  model_import->add_option("--out", mi.out, "model file to write")->required();
  add_common(model_import, mi.common);
  tool::FitLdaOptions fl;
  auto* fit_lda = model_cmd->add_subcommand("fit-lda", "fit an LDA (scikit-learn's svd solver) on extracted features");
  fit_lda->add_option("--features", fl.features, ".npy (windows, ...) from myoflow extract")->required();
  fit_lda->add_option("--labels", fl.labels, "labels.npy from myoflow extract")->required();
  fit_lda->add_option("--out", fl.out, "model file to write")->required();
  add_common(fit_lda, fl.common);
  tool::ModelPublishOptions mp;
  auto* model_publish = model_cmd->add_subcommand("publish", "send a model file to running infer stages as a ModelUpdate");
  model_publish->add_option("file", mp.file, "model file")->required();
  model_publish->add_option("--topic", mp.topic, "ModelUpdate topic")->capture_default_str();
  model_publish->add_option("--transport", mp.transport, "iox or dds")->capture_default_str();
  model_publish->add_option("--wait", mp.wait_s, "seconds to wait for a subscriber")->capture_default_str();
  model_publish->add_flag("--corrupt", mp.corrupt, "flip one byte after the checksum (to test rejection)");
  tool::PredictOptions pr;
  auto* predict = app.add_subcommand("predict", "class probabilities of every window of a feature .npy (eval mode, batched)");
  predict->add_option("--model", pr.model, "model file")->required();
  predict->add_option("--features", pr.features, ".npy (windows, ...)")->required();
  predict->add_option("--out", pr.out, "probabilities .npy (windows, classes)")->required();
  predict->add_option("--labels", pr.labels, "labels.npy: also print the accuracy");
  tool::RelabelOptions rl;
  auto* relabel_cmd = app.add_subcommand(
      "relabel", "pseudo-labels of a softmax .npy: the SCADANN stability heuristic or MV; -1 marks removed windows");
  relabel_cmd->add_option("--probs", rl.probs, "probabilities .npy (windows, classes), float32 or float64")->required();
  relabel_cmd->add_option("--out", rl.out, "pseudo-labels .npy (windows,) int32, -1 = removed")->required();
  relabel_cmd->add_option("--method", rl.method, "heuristic or mv")->capture_default_str();
  relabel_cmd->add_flag("--look-back", rl.look_back, "heuristic: relabel back to the entropy jump on kept transitions");
  relabel_cmd->add_option("--threshold", rl.threshold, "heuristic: stability threshold theta (0.85 for 7 classes)")
      ->capture_default_str();
  relabel_cmd->add_option("--window-s", rl.window_s, "heuristic: stability window W")->capture_default_str();
  relabel_cmd->add_option("--max-unstable-s", rl.max_unstable_s, "heuristic: longest instability kept")->capture_default_str();
  relabel_cmd->add_option("--look-back-s", rl.look_back_s, "heuristic: look-back length")->capture_default_str();
  relabel_cmd->add_option("--mv-half-window-s", rl.mv_half_window_s, "mv: window before (and after) each window")
      ->capture_default_str();
  relabel_cmd->add_option("--hop-s", rl.hop_s, "hop between windows")->capture_default_str();
  relabel_cmd->add_option("--offsets", rl.offsets, "int .npy of sequence boundaries 0 .. windows, each run on its own");
  relabel_cmd->add_option("--labels", rl.labels, "true labels .npy: also print the pseudo-label accuracy");
  relabel_cmd->add_flag("--per-recording", rl.per_recording, "run on each run of equal --labels on its own (training sessions)");

  const auto add_training = [](CLI::App* c, tool::TrainCommonOptions& t) {
    c->add_option("--lr", t.lr, "learning rate (default: the reference's for the architecture)");
    c->add_option("--batch", t.batch, "batch size (default: the method's reference value)");
    c->add_option("--max-epochs", t.max_epochs, "epoch limit (default 500)");
    c->add_option("--patience", t.patience, "early-stopping patience in epochs (default 10)");
    c->add_option("--seed", t.seed, "seed of splits, shuffles, dropout and VAT noise")->capture_default_str();
    c->add_option("--threads", t.threads, "threads of the matrix products, 1 or 2 (same results)")->capture_default_str();
    c->add_option("--log", t.log, "append one JSON line per epoch to this file");
    c->add_flag("--quiet", t.quiet, "no progress lines");
  };
  const auto add_data = [](CLI::App* c, tool::DataSpec& d) {
    c->add_option("--features", d.features, "feature set the model reads")->capture_default_str();
    c->add_option("--options", d.options, "feature-set parameters <set>.<key>=<value>")->delimiter(',');
    c->add_option("--filter", d.filter, "streaming, reference (per window, as the paper) or none")->capture_default_str();
    c->add_option("--window-ms", d.window_ms, "window length")->capture_default_str();
    c->add_option("--hop-ms", d.hop_ms, "hop between windows")->capture_default_str();
  };
  tool::TrainOptions tr;
  auto* train_cmd = app.add_subcommand("train", "train a model on labelled data (a source URI or an extract folder)");
  train_cmd->add_option("--source", tr.data.source, "labelled data: source URI or `myoflow extract` folder")->required();
  train_cmd->add_option("--arch", tr.arch, "convnet, tsd-dnn or lda")->capture_default_str();
  train_cmd->add_option("--init", tr.init, "start from this model (recalibration); its feature settings are used");
  train_cmd->add_option("--classes", tr.classes, "gesture ids that are classes, in order (default: every id found)")->delimiter(',');
  train_cmd->add_option("--validation", tr.validation, "held-out fraction for early stopping")->capture_default_str();
  train_cmd->add_option("--training-data", tr.training_data, "provenance written into the model (default: the source)");
  train_cmd->add_option("--out", tr.out, "model file to write")->required();
  add_data(train_cmd, tr.data);
  add_training(train_cmd, tr.common);
  tool::AdaptOptions ad;
  auto* adapt_cmd = app.add_subcommand("adapt", "adapt a trained network to an unlabelled session (no target label is read)");
  adapt_cmd->add_option("--model", ad.model, "the trained model (source)")->required();
  adapt_cmd->add_option("--source", ad.source, "labelled source data: URI or extract folder (all but adabn)");
  adapt_cmd->add_option("--target", ad.target, "unlabelled target session: URI or extract folder")->required();
  adapt_cmd->add_option("--method", ad.method, "one of " + adapt::method_list())->capture_default_str();
  adapt_cmd->add_option("--scope", ad.scope, "pseudo-labels over the whole session or per recording")->capture_default_str();
  adapt_cmd->add_option("--threshold", ad.threshold, "scadann: stability threshold")->capture_default_str();
  adapt_cmd->add_flag("--no-look-back", ad.no_look_back, "scadann: no look-back at transitions");
  adapt_cmd->add_flag("--reference-steps", ad.reference_steps, "dann, scadann: the authors' two steps per iteration");
  adapt_cmd->add_option("--replay", ad.replay, "scadann: earlier sessions' pseudo-labelled extract folders");
  adapt_cmd->add_option("--pseudo-out", ad.pseudo_out, "mv, scadann: write the pseudo-labels (.npy, -1 dropped)");
  adapt_cmd->add_option("--out", ad.out, "model file to write")->required();
  add_training(adapt_cmd, ad.common);

  tool::EvaluateOptions ev;
  const auto add_eval = [&ev](CLI::App* c) {
    c->add_option("--data", ev.data, "the dataset's root folder (e.g. ../shared/data/3dc-dataset), or `bundled`: "
                                     "the repository's 3DC Participant1 (3dc-within; or a .myob) or Kanoga subject "
                                     "(kanoga-crossday)")->required();
    c->add_option("--participants", ev.participants, "3dc-within, longterm3dc-*: participants (longterm3dc: default "
                                                     "every folder but 10 and 11)")->delimiter(',')->capture_default_str();
    c->add_option("--archs", ev.archs, "3dc-within: convnet, tsd-dnn, lda-td, lda-ninapro, lda-sampen, lda-lsf9, "
                                       "lda-tdpsd, lda-tsd; longterm3dc-*: convnet, tsd-dnn (default all)")->delimiter(',');
    c->add_option("--subjects", ev.subjects, "kanoga-crossday, kanoga-live: subjects")->delimiter(',')->capture_default_str();
    c->add_option("--days", ev.days, "kanoga-crossday, kanoga-live: days to adapt to")->delimiter(',')->capture_default_str();
    c->add_option("--methods", ev.methods, "calibration methods (default all)")->delimiter(',');
    c->add_option("--seed", ev.seed, "seed of splits, orders and training")->capture_default_str();
    c->add_option("--max-epochs", ev.max_epochs, "epoch limit per training (default 500; --quick: 3)");
    c->add_flag("--quick", ev.quick, "short mode: one participant/subject, few cycles/days, 3 epochs (seconds)");
    c->add_option("--jobs", ev.jobs, "participants (subjects) run in parallel on this many threads; same results")
        ->capture_default_str();
    c->add_option("--paper-dir", ev.paper_dir, "folder of the paper's tables (default: the repository's tools/myoflow/paper)");
    c->add_option("--out", ev.out_dir, "folder for the .md and .csv tables")->capture_default_str();
    c->add_option("--pace", ev.pace, "kanoga-live: pace of the stream (realtime, fast, x<factor>)")->capture_default_str();
    c->add_option("--policy", ev.policy, "kanoga-live: adapt's policy")->capture_default_str();
    c->add_option("--adapt", ev.adapt_params, "kanoga-live: an adapt stage parameter, key=value (myoflow-adapt "
                                              "--describe), after the demo's own; repeatable");
  };
  auto* eval_cmd = app.add_subcommand(
      "eval", "run an evaluation protocol (3dc-within, kanoga-crossday, kanoga-live, longterm3dc-offline, longterm3dc-dynamic): "
              "per participant and session "
              "accuracy, Friedman ranks, Holm p, Cohen's dz, the paper's figures beside ours; Markdown and CSV");
  eval_cmd->add_option("protocol", ev.protocol, "3dc-within, kanoga-crossday, kanoga-live, longterm3dc-offline or longterm3dc-dynamic")
      ->required();
  add_eval(eval_cmd);
  auto* evaluate_cmd = app.add_subcommand("evaluate", "the same as `eval <protocol>`, with --protocol");
  evaluate_cmd->add_option("--protocol", ev.protocol, "as eval's protocol")->capture_default_str();
  add_eval(evaluate_cmd);

  auto* graph = app.add_subcommand("graph", "graph files: check them, draw them");
  graph->require_subcommand(1);
  std::string graph_file;
  std::vector<std::string> graph_overrides;
  auto* graph_check = graph->add_subcommand("check", "validate a graph file: stages, parameters, edges, types, transports");
  graph_check->add_option("file", graph_file, "graph file (YAML)")->required();
  graph_check->add_option("overrides", graph_overrides, "node.key=value overrides");
  auto* graph_dot = graph->add_subcommand("dot", "the graph in Graphviz dot on stdout");
  graph_dot->add_option("file", graph_file, "graph file (YAML)")->required();
  graph_dot->add_option("overrides", graph_overrides, "node.key=value overrides");
  const std::string web_help = "serve the web monitor on ADDR:PORT (default " + std::string(default_web) +
                               "; 0 as the port: any free one); put it after the graph file";
  pipeline::LaunchOptions lo;
  auto* launch = app.add_subcommand("launch", "check a graph, start RouDi and every node, supervise, stop cleanly");
  launch->add_option("file", graph_file, "graph file (YAML)")->required();
  launch->add_option("overrides", graph_overrides, "node.key=value overrides, e.g. ingest.pace=realtime");
  launch->add_option("--work-dir", lo.work_dir, "folder for the nodes' logs (default: a new one under /tmp)");
  launch->add_option("--timeout", lo.timeout_s, "stop the graph after this many seconds (0: no limit)")->capture_default_str();
  launch->add_flag("--quiet", lo.quiet, "no per-node status lines and no live view");
  launch->add_flag("--json", lo.json, "live view as one JSON object per node per period on stdout (docs/operating.md)");
  launch->add_option("--status-every", lo.status_period_s, "seconds between live-view updates (0: 1 on a terminal, else 5)")
      ->capture_default_str();
  launch->add_option("--host", lo.host, "multi-host graph: which of its settings.hosts this is (default: the hostname)");
  launch->add_flag("--preflight", lo.preflight_only, "check the graph and the machine (pools, /dev/shm, DDS), start nothing");
  auto* launch_web = launch->add_option("--web", lo.web, web_help)->expected(0, 1);
  launch->add_option("--web-token", lo.web_token, "the web monitor's action token (default: a fresh random one, printed)");

  pipeline::AttachOptions ao;
  auto* monitor_cmd = app.add_subcommand("monitor", "the web monitor for a graph already running on this host "
                                                    "(docs/operating.md, The web monitor)");
  monitor_cmd->add_option("file", graph_file, "the graph file it was launched from (YAML)")->required();
  monitor_cmd->add_option("overrides", graph_overrides, "the node.key=value overrides it was launched with");
  monitor_cmd->add_option("--web", ao.web, "ADDR:PORT to serve on")->capture_default_str();
  monitor_cmd->add_option("--web-token", ao.web_token, "the action token (default: a fresh random one, printed)");
  monitor_cmd->add_option("--logs", ao.log_dir, "where the nodes' <node>.log are (default: the graph's settings.log_dir)");
  monitor_cmd->add_option("--host", ao.host, "multi-host graph: which of its settings.hosts this is (default: the hostname)");
  monitor_cmd->add_option("--timeout", ao.timeout_s, "end after this many seconds (0: at Ctrl-C)")->capture_default_str();

  auto* record_cmd = app.add_subcommand("record", "recordings of myoflow-record: show one, export it (docs/record.md)");
  record_cmd->require_subcommand(1);
  tool::RecordInfoOptions ri;
  auto* record_info = record_cmd->add_subcommand("info", "header, streams, counts, index, torn tail or damage of a recording");
  record_info->add_option("recording", ri.path, "a .myorec segment or the folder of a recording")->required();
  tool::RecordExportOptions re;
  auto* record_export = record_cmd->add_subcommand("export", "a recording's messages as .npy arrays or CSV, one set per topic");
  record_export->add_option("recording", re.path, "a .myorec segment or the folder of a recording")->required();
  record_export->add_option("--out", re.out, "output folder")->required();
  record_export->add_option("--format", re.format, "npy or csv")->capture_default_str();
  record_export->add_option("--topic", re.topics, "only these topics (repeat the option)");

  auto* version = app.add_subcommand("version", "print the version and schema version");

  CLI11_PARSE(app, argc, argv);
  try {
    if (demo_cmd->parsed()) {
      if (demo_web->count() > 0 && demo.web.empty()) demo.web = default_web;
      return tool::run_demo(demo);
    }
    if (roudi_cmd->parsed()) {
      fmt::print("{}", runtime::render_roudi_toml(runtime::default_mempools(), roudi_group));
      return 0;
    }
    if (bt_cmd->parsed()) {
      bt.command_line = tool::shell_join(argc, argv);
      return tool::run_bench_transport(bt);
    }
    if (bc_cmd->parsed()) {
      bc.command_line = tool::shell_join(argc, argv);
      return tool::run_bench_compute(bc);
    }
    if (bi_cmd->parsed()) {
      bi.command_line = tool::shell_join(argc, argv);
      return tool::run_bench_inference(bi);
    }
    if (ba_cmd->parsed()) {
      ba.command_line = tool::shell_join(argc, argv);
      return tool::run_bench_adapt(ba);
    }
    if (bl_cmd->parsed()) {
      bl.command_line = tool::shell_join(argc, argv);
      return tool::run_bench_latency(bl);
    }
    if (ex_cmd->parsed()) {
      ex.sets = features::split_list(ex_sets);
      ex.options = features::split_list(ex_options);
      return tool::run_extract(ex, ex_out);
    }
    if (feat_list->parsed()) return tool::run_features_list(list_plugins);
    if (model_info->parsed()) return tool::run_model_info(info_path);
    if (model_import->parsed()) return tool::run_model_import(mi);
    if (fit_lda->parsed()) return tool::run_fit_lda(fl);
    if (predict->parsed()) return tool::run_predict(pr);
    if (train_cmd->parsed()) return tool::run_train(tr);
    if (adapt_cmd->parsed()) {
      ad.heuristic_given = adapt_cmd->count("--threshold") + adapt_cmd->count("--no-look-back") > 0;
      return tool::run_adapt(ad);
    }
    if (eval_cmd->parsed() || evaluate_cmd->parsed()) {
      const CLI::App* c = eval_cmd->parsed() ? eval_cmd : evaluate_cmd;
      ev.lists_given = c->count("--participants") + c->count("--subjects") + c->count("--days") > 0;
      ev.participants_given = c->count("--participants") > 0;
      return tool::run_evaluate(ev);
    }
    if (relabel_cmd->parsed()) return tool::run_relabel(rl);
    if (model_publish->parsed()) return tool::run_model_publish(mp);
    if (graph_check->parsed() || graph_dot->parsed() || launch->parsed() || monitor_cmd->parsed()) {
      auto g = pipeline::load_graph(graph_file);
      pipeline::apply_overrides(g, graph_overrides);
      const std::string bin = runtime::executable_dir();
      if (monitor_cmd->parsed()) {
        ao.bin_dir = bin;
        return pipeline::attach_web_monitor(g, ao);
      }
      if (launch->parsed()) {
        if (launch_web->count() > 0 && lo.web.empty()) lo.web = default_web;
        lo.work_dir = tool::make_work_dir(lo.work_dir, "myoflow-launch");
        lo.bin_dir = bin;
        const int code = pipeline::launch(g, lo);
        if (!lo.json && !lo.preflight_only) tool::print_node_outputs(g, lo.work_dir);
        return code;
      }
      const auto r = pipeline::check_graph(g, bin);
      for (const auto& d : r.errors) fmt::print(stderr, "{}\n", d.text());
      if (!r.ok()) return static_cast<int>(Exit::usage);
      if (graph_dot->parsed())
        fmt::print("{}", pipeline::to_dot(g, r));
      else
        fmt::print("{}: {} nodes, {} edges: ok\n", graph_file, g.nodes.size(), r.edges.size());
      return 0;
    }
    if (feat_check->parsed()) return tool::run_features_check(fc);
    if (record_info->parsed()) return tool::run_record_info(ri);
    if (record_export->parsed()) return tool::run_record_export(re);
    if (version->parsed()) {
      fmt::print("myoflow {} (schema version {})\n", MYOFLOW_VERSION, msg::schema_version);
      return 0;
    }
  } catch (const Error& e) {
    log::error("{}", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    log::error("internal error: {}", e.what());
    return static_cast<int>(Exit::software);
  }
  return 0;
}
