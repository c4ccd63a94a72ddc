#include "eval_methods.hpp"

#include <fmt/format.h>

#include "myoflow/adapt/heuristic_rule.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/relabel/stability.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::tool {

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names = {
      "none", "recalibration", "adabn", "adabn-last-batch", "dann", "dann-reference", "vada", "dirt-t", "mv",
      "scadann", "scadann-reference", "scadann-short", "scadann-short-no-look-back", "scadann-bn",
      // scadann-bn's parts on their own, and with VADA / VADA + DIRT-T as step 1 (docs/adaptation.md)
      "scadann-cal", "scadann-cal-bn-pre", "scadann-cal-bn-post", "scadann-cal-vada-bn", "scadann-cal-dirt-t",
      "scadann-cal-dirt-t-bn"};
  return names;
}

std::vector<std::int32_t> run_method(const std::string& m, model::Network& net, const MethodInputs& in) {
  const auto fit = [&](adapt::FitConfig f) {
    f.seed = in.seed;
    if (in.max_epochs > 0) f.max_epochs = in.max_epochs;
    return f;
  };
  adapt::FitConfig f = fit(adapt::fit_config(in.batch));
  f.resume = in.optimizer;
  std::vector<std::int32_t> pseudo;
  if (m == "none") {
  } else if (m == "recalibration") {
    if (in.target_labelled == nullptr) throw Error(Exit::software, "recalibration needs the target's labels");
    adapt::train_supervised(net, *in.target_labelled, f);
  } else if (m == "adabn" || m == "adabn-last-batch") {
    adapt::AdaBnConfig c;
    c.mode = m == "adabn" ? adapt::AdaBnMode::full_target : adapt::AdaBnMode::last_batch;
    c.batch = in.batch;
    c.seed = in.seed;
    adapt::adabn(net, *in.target, c);
  } else if (m == "dann" || m == "dann-reference") {
    adapt::DannConfig c;
    c.fit = f;
    c.reference_steps = m == "dann-reference";
    adapt::dann(net, *in.source, *in.target, c);
  } else if (m == "vada" || m == "dirt-t") {
    adapt::VadaConfig c;
    c.fit = f;
    const auto rv = adapt::vada(net, *in.source, *in.target, c);
    if (m == "dirt-t") {
      adapt::DirtTConfig d;
      d.fit = fit(adapt::fit_config(in.batch));
      if (rv.best_epoch >= 0) d.fit.resume = std::make_shared<model::AdamState>(rv.optimizer);
      adapt::dirt_t(net, *in.target, d);
    }
  } else if (m == "mv") {
    adapt::MvConfig c;
    c.fit = f;
    c.fit.validation_fraction = 0.2;
    if (in.per_recording) c.scope = adapt::Scope::recording;
    adapt::mv(net, *in.source, *in.target, c, &pseudo);
  } else if (m == "scadann" || m == "scadann-reference" || m.rfind("scadann-short", 0) == 0) {
    adapt::ScadannConfig c;
    c.dann.fit = f;
    c.reference_steps = c.dann.reference_steps = m == "scadann-reference";
    c.fit = fit(adapt::fit_config(in.batch, 0.2));
    // Lengths for 1.5 s gestures: 0.5 s buffer, 1 s longest kept instability, 0.25 s look-back
    // (or none: streams that switch motion abruptly have no reaction delay to look back over).
    if (in.per_recording) {
      c.scope = adapt::Scope::recording;
      c.heuristic = relabel::StabilityConfig{};  // no look-back
    }
    if (m.rfind("scadann-short", 0) == 0)
      c.heuristic = relabel::stability_config_from_seconds(0.5, 1.0, 0.25, 0.05, 0.65, m == "scadann-short");
    const std::vector<adapt::Dataset> no_replay;
    const auto r = adapt::scadann(net, *in.source, *in.target, in.replay != nullptr ? *in.replay : no_replay, c);
    pseudo = r.pseudo_labels;
    if (in.replay != nullptr) in.replay->push_back(r.pseudo_labelled);
  } else if (m == "scadann-bn" || m.rfind("scadann-cal", 0) == 0) {
    // scadann-bn: SCADANN with the heuristic's lengths from the labelled calibration session and
    // the calibration model (heuristic_rule.hpp, never a target label), the target's batch-norm
    // statistics (full-target AdaBN) before step 2 labels it and again after step 3.
    // scadann-cal[-bn-pre|-bn-post]: the lengths alone, or with one of the two; -vada, -dirt-t:
    // VADA or VADA + DIRT-T as step 1 instead of DANN; -bn: both statistics steps.
    const std::string parts = m == "scadann-bn" ? "scadann-cal-bn" : m;
    const auto has = [&](const char* part) { return parts.find(part) != std::string::npos; };
    adapt::ScadannConfig c;
    adapt::CalibrationHolds holds;
    c.heuristic = adapt::heuristic_from_calibration(*in.source, net, in.hop_s, in.window_s, {}, &holds);
    log::debug("{}: calibration holds {} segments (median of {} runs), lag {}; window {}, longest instability {}, "
               "look-back {} ({} segments)", m, holds.hold, holds.runs, holds.lag, c.heuristic.window,
               c.heuristic.max_unstable, c.heuristic.look_back ? "on" : "off", c.heuristic.look_back_segments);
    if (in.per_recording) c.scope = adapt::Scope::recording;
    c.dann.fit = f;
    c.fit = fit(adapt::fit_config(in.batch, 0.2));
    if (has("-vada") || has("-dirt-t")) {
      c.step1 = has("-dirt-t") ? adapt::ScadannStep1::vada_dirt_t : adapt::ScadannStep1::vada;
      c.vada.fit = f;
      c.dirt_t.fit = fit(adapt::fit_config(in.batch));
    }
    c.bn_before_labels = has("-bn") && !has("-bn-post");
    c.bn_after = has("-bn") && !has("-bn-pre");
    const std::vector<adapt::Dataset> no_replay;
    const auto r = adapt::scadann(net, *in.source, *in.target, in.replay != nullptr ? *in.replay : no_replay, c);
    pseudo = r.pseudo_labels;
    if (in.replay != nullptr) in.replay->push_back(r.pseudo_labelled);
  } else {
    throw Error(Exit::usage, "--methods: {} is not one of {}", m, fmt::join(method_names(), ", "));
  }
  return pseudo;
}

}  // namespace myoflow::tool
