// `myoflow train` and `myoflow adapt`: supervised training (and recalibration) of a model from
// labelled data, and unsupervised adaptation of a trained network to an unlabelled session.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include "commands.hpp"
#include "myoflow/adapt/extracted.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/adapt/registry.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/lda.hpp"
#include "myoflow/model/threads.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/text.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::tool {

namespace {

/// One status line per epoch on stderr (rewritten in place on a terminal), and one JSON object
/// per epoch in the log file when there is one.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(const std::string& log_path) : tty_(isatty(STDERR_FILENO) == 1) {
    if (!log_path.empty()) {
      log_.open(log_path, std::ios::app);
      if (!log_) throw Error(Exit::usage, "cannot write the training log {}", log_path);
    }
  }
  ~ProgressPrinter() {
    if (tty_ && open_line_) std::fputc('\n', stderr);
  }
  adapt::ProgressFn fn() {
    return [this](const adapt::Progress& p) { print(p); };
  }

 private:
  void print(const adapt::Progress& p) {
    if (p.phase != phase_) {
      if (tty_ && open_line_) std::fputc('\n', stderr);
      phase_ = p.phase;
      best_ = p.epoch;
    }
    if (p.improved) best_ = p.epoch;
    // Early stopping ends at best + 11 at the latest: that bounds the time left.
    const int last = std::min(p.max_epochs, best_ + 12);
    const double per_epoch = p.elapsed_s / (p.epoch + 1);
    const double left = per_epoch * std::max(0, last - p.epoch - 1);
    const std::string acc = p.val_accuracy >= 0 ? fmt::format("  val acc {:5.1f} %", 100 * p.val_accuracy) : "";
    fmt::print(stderr, "{}{:<15} epoch {:>3}  train {:.4f}  val {:.4f}{}  lr {:.2e}  {:6.1f} s  <= {:.0f} s left{}",
               tty_ ? "\r" : "", p.phase, p.epoch + 1, p.train_loss, p.val_loss, acc, p.lr, p.elapsed_s, left,
               tty_ ? "" : "\n");
    std::fflush(stderr);
    open_line_ = true;
    if (log_)
      log_ << fmt::format(
          "{{\"phase\":\"{}\",\"epoch\":{},\"train_loss\":{},\"val_loss\":{},\"val_accuracy\":{},\"lr\":{},\"elapsed_s\":{},"
          "\"improved\":{}}}\n",
          p.phase, p.epoch, p.train_loss, p.val_loss, p.val_accuracy, p.lr, p.elapsed_s, p.improved ? "true" : "false")
           << std::flush;
  }

  bool tty_;
  bool open_line_ = false;
  std::string phase_;
  int best_ = 0;
  std::ofstream log_;
};

model::ModelMeta meta_for(const DataSpec& spec, const LoadedData& d, const std::vector<std::int32_t>& classes,
                          const std::string& training_data, std::uint64_t version) {
  model::ModelMeta m;
  for (auto c : classes) m.class_names.push_back(std::to_string(c));
  m.feature_set = spec.features;
  for (const auto& opt : spec.options) {
    const auto dot = opt.find('.'), eq = opt.find('=');
    if (dot != std::string::npos && eq != std::string::npos && eq > dot)
      m.feature_params.emplace_back(opt.substr(dot + 1, eq - dot - 1), opt.substr(eq + 1));
  }
  m.filter_mode = spec.filter;
  m.window_ms = spec.window_ms;
  m.hop_ms = spec.hop_ms;
  m.n_channels = d.n_channels;
  m.sample_rate_hz = d.sample_rate_hz;
  m.training_data = training_data;
  m.created_utc = runtime::utc_now_iso8601();
  m.model_version = version;
  return m;
}

std::vector<std::int32_t> found_classes(const LoadedData& d) {
  std::vector<std::int32_t> ids;
  for (auto v : d.labels)
    if (v >= 0 && std::find(ids.begin(), ids.end(), v) == ids.end()) ids.push_back(v);
  std::sort(ids.begin(), ids.end());
  return ids;
}

adapt::FitConfig fit_from(const TrainCommonOptions& o, adapt::FitConfig base, ProgressPrinter& pp,
                          std::shared_ptr<const model::AdamState> resume = nullptr) {
  base.resume = std::move(resume);
  if (o.lr > 0) base.lr = o.lr;
  if (o.batch > 0) base.batch = o.batch;
  if (o.max_epochs > 0) base.max_epochs = o.max_epochs;
  if (o.patience > 0) base.patience = o.patience;
  base.seed = o.seed;
  if (!o.quiet) base.progress = pp.fn();
  return base;
}

}  // namespace

int run_train(const TrainOptions& o) {
  if (o.out.empty()) throw Error(Exit::usage, "--out is required");
  model::set_threads(o.common.threads);
  std::unique_ptr<model::Network> net;
  model::ModelMeta init_meta;
  DataSpec spec = o.data;
  std::vector<std::int32_t> classes;
  if (!o.init.empty()) {
    const model::ModelFile f = model::load(o.init);
    init_meta = f.meta;
    spec = spec_from_model(f.meta, o.data.source);  // the model decides how windows are made
    classes = adapt::class_ids(f.meta);
    if (f.meta.architecture != "lda") net = model::network_from_model_file(f);
  }
  const LoadedData d = load_data(spec, classes.empty() ? o.classes : classes);
  if (classes.empty()) classes = o.classes.empty() ? found_classes(d) : o.classes;
  const adapt::Dataset labelled = labelled_only(d.data, spec.source.c_str());
  const std::string arch = o.init.empty() ? o.arch : init_meta.architecture;
  model::ModelMeta meta = meta_for(spec, d, classes, o.training_data.empty() ? spec.source : o.training_data,
                                   o.init.empty() ? 1 : init_meta.model_version + 1);
  if (arch == "lda") {
    const auto lda = model::Lda::fit(as_matrix(labelled), labelled.y);
    if (lda.n_classes() != classes.size())
      throw Error(Exit::data, "{}: {} classes have windows, {} were asked for", spec.source, lda.n_classes(),
                  classes.size());
    model::save(lda.to_model_file(meta), o.out);
    fmt::print("lda: fitted on {} windows x {} values ({} classes) -> {}\n", labelled.size(), labelled.example_size,
               classes.size(), o.out);
    return 0;
  }
  if (!net) net = make_network(arch, d.shape, classes.size(), o.common.seed);
  if (net->input_size() != labelled.example_size)
    throw Error(Exit::data, "{}: windows of {} values, the model reads {}", spec.source, labelled.example_size,
                net->input_size());
  ProgressPrinter pp(o.common.log);
  adapt::FitConfig fit = fit_from(o.common, adapt::FitConfig{}, pp, o.init.empty() ? nullptr : adapt::load_optimizer(o.init));
  fit.validation_fraction = o.validation;
  const adapt::FitResult r = adapt::train_supervised(*net, labelled, fit);
  model::save(model::to_model_file(*net, meta), o.out);
  if (r.best_epoch >= 0) adapt::save_optimizer(o.out, r.optimizer);
  fmt::print("{}: {} on {} windows, {} epochs (best {}, validation loss {:.4f}) in {:.1f} s -> {}\n", arch,
             o.init.empty() ? "trained" : "recalibrated", labelled.size(), r.epochs, r.best_epoch + 1, r.best_val,
             r.seconds, o.out);
  return 0;
}

int run_adapt(const AdaptOptions& o) {
  if (o.out.empty()) throw Error(Exit::usage, "--out is required");
  model::set_threads(o.common.threads);
  const model::ModelFile f = model::load(o.model);
  if (f.meta.architecture == "lda")
    throw Error(Exit::usage, "{} is an LDA; adaptation methods train networks (use myoflow train --init to refit)",
                o.model);
  auto net = model::network_from_model_file(f);
  const std::vector<std::int32_t> classes = adapt::class_ids(f.meta);
  const std::string& m = o.method;
  const adapt::Method& method = adapt::find_method(m);
  adapt::Dataset source;
  if (method.needs_source) {
    if (o.source.empty()) throw Error(Exit::usage, "--method {} needs --source (the labelled data)", m);
    source = labelled_only(load_data(spec_from_model(f.meta, o.source), classes).data, o.source.c_str());
  }
  // The target's labels are never looked at: only its windows go on (adapt::Examples).
  const adapt::Examples target = load_data(spec_from_model(f.meta, o.target), classes).data;
  ProgressPrinter pp(o.common.log);
  if (o.scope != "session" && o.scope != "recording")
    throw Error(Exit::usage, "--scope {} is not one of session, recording", o.scope);
  std::vector<adapt::Dataset> replay;
  for (const auto& dir : o.replay) replay.push_back(labelled_only(load_data(spec_from_model(f.meta, dir), classes).data, dir.c_str()));

  adapt::MethodInputs in;
  in.source = method.needs_source ? &source : nullptr;
  in.target = &target;
  in.replay = &replay;
  in.resume = adapt::load_optimizer(o.model);  // null: none kept beside the model
  in.fit = {o.common.lr, o.common.batch, o.common.max_epochs, o.common.patience, o.common.seed,
            o.common.quiet ? adapt::ProgressFn{} : pp.fn()};
  in.scope = o.scope == "recording" ? adapt::Scope::recording : adapt::Scope::session;
  if (f.meta.hop_ms > 0) in.hop_s = f.meta.hop_ms / 1e3;
  if (f.meta.window_ms > 0) in.window_s = f.meta.window_ms / 1e3;
  in.reference_steps = o.reference_steps;
  if (m == "scadann" || m == "scadann-reference") {
    relabel::StabilityConfig h = adapt::with_look_back();
    h.threshold = o.threshold;
    h.look_back = !o.no_look_back;
    in.heuristic = h;
  } else if (o.heuristic_given) {
    throw Error(Exit::usage, "--threshold and --no-look-back set scadann's own heuristic; {} chooses its own lengths", m);
  }
  const adapt::MethodResult r = method.run(*net, in);
  const std::vector<std::int32_t>& pseudo = r.pseudo_labels;
  const std::string& summary = r.summary;
  const model::AdamState& last = r.optimizer;
  if (!o.pseudo_out.empty() && !pseudo.empty()) {
    // Gesture ids (not class indices), -1 where dropped: what labels.npy holds.
    std::vector<std::int32_t> ids(pseudo.size());
    for (std::size_t i = 0; i < pseudo.size(); ++i) ids[i] = pseudo[i] >= 0 ? classes[static_cast<std::size_t>(pseudo[i])] : -1;
    runtime::write_npy(o.pseudo_out, {ids.size()}, ids.data());
  }
  model::ModelMeta meta = f.meta;
  meta.model_version = f.meta.model_version + 1;
  meta.created_utc = runtime::utc_now_iso8601();
  meta.training_data = fmt::format("{} adapted by {} to {}", f.meta.training_data, m, o.target);
  model::save(model::to_model_file(*net, meta), o.out);
  if (!last.m.empty()) adapt::save_optimizer(o.out, last);
  fmt::print("{}: {} -> {}\n", m, summary, o.out);
  return 0;
}

}  // namespace myoflow::tool
