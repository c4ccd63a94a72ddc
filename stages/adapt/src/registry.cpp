// The table of adaptation methods (registry.hpp): each entry sets up its method's config from
// the method's defaults and the caller's overrides, and runs it.
#include "myoflow/adapt/registry.hpp"

#include <fmt/format.h>

#include "myoflow/adapt/heuristic_rule.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::adapt {
namespace {

// A phase's FitConfig: the method's own, with what the caller overrides.
FitConfig fit(FitConfig f, const MethodInputs& in, std::shared_ptr<const model::AdamState> resume = nullptr) {
  const FitOverrides& o = in.fit;
  if (o.lr > 0) f.lr = o.lr;
  if (o.batch > 0) f.batch = o.batch;
  if (o.max_epochs > 0) f.max_epochs = o.max_epochs;
  if (o.patience > 0) f.patience = o.patience;
  f.seed = o.seed;
  f.progress = o.progress;
  f.resume = std::move(resume);
  return f;
}

const Dataset& source_of(const MethodInputs& in, std::string_view name) {
  if (in.source == nullptr) throw Error(Exit::usage, "{} needs the labelled source data", name);
  return *in.source;
}

const Examples& target_of(const MethodInputs& in, std::string_view name) {
  if (in.target == nullptr) throw Error(Exit::software, "{}: no target windows were given", name);
  return *in.target;
}

// A target batch-norm step as the caller asks for it (MethodInputs::bn_weight, shifted_bn_prior).
AdaBnConfig target_bn_config(const MethodInputs& in) {
  AdaBnConfig c;
  c.target_weight = in.bn_weight;
  if (in.shifted_bn_prior) c.shifted_from = in.source;
  return c;
}

std::string epochs(const FitResult& r) { return fmt::format("{} epochs, best {}", r.epochs, r.best_epoch + 1); }

MethodResult run_adabn(model::Network& net, const MethodInputs& in, AdaBnMode mode) {
  const Examples& target = target_of(in, "adabn");
  AdaBnConfig c = mode == AdaBnMode::full_target ? target_bn_config(in) : AdaBnConfig{};
  c.mode = mode;
  c.seed = in.fit.seed;
  if (in.fit.batch > 0) c.batch = in.fit.batch;
  adabn(net, target, c);
  MethodResult r;
  r.summary = mode == AdaBnMode::full_target
                  ? fmt::format("batch-norm statistics {:.0f} % of the way to those of {} target windows", 100 * in.bn_weight,
                                target.size())
                  : fmt::format("batch-norm statistics of train-mode passes over {} target windows", target.size());
  return r;
}

MethodResult run_dann(model::Network& net, const MethodInputs& in, bool reference) {
  DannConfig c;
  c.fit = fit(c.fit, in, in.resume);
  c.reference_steps = reference || in.reference_steps;
  MethodResult r;
  const FitResult f = dann(net, source_of(in, "dann"), target_of(in, "dann"), c);
  r.optimizer = f.optimizer;
  r.summary = "dann " + epochs(f);
  return r;
}

MethodResult run_vada(model::Network& net, const MethodInputs& in, bool then_dirt_t) {
  VadaConfig c;
  c.fit = fit(c.fit, in, in.resume);
  const Examples& target = target_of(in, "vada");
  const FitResult v = vada(net, source_of(in, "vada"), target, c);
  MethodResult r;
  r.optimizer = v.optimizer;
  r.summary = "vada " + epochs(v);
  if (then_dirt_t) {
    // DIRT-T starts from the VADA checkpoint, its optimiser included (notes section 7.3).
    DirtTConfig d;
    d.fit = fit(d.fit, in, v.best_epoch >= 0 ? std::make_shared<model::AdamState>(v.optimizer) : in.resume);
    const FitResult t = dirt_t(net, target, d);
    if (t.best_epoch >= 0) r.optimizer = t.optimizer;
    r.summary += "; dirt-t " + epochs(t);
  }
  return r;
}

MethodResult run_mv(model::Network& net, const MethodInputs& in) {
  MvConfig c;
  c.fit = fit(c.fit, in, in.resume);
  c.scope = in.scope;
  MethodResult r;
  const FitResult f = mv(net, source_of(in, "mv"), target_of(in, "mv"), c, &r.pseudo_labels);
  r.optimizer = f.optimizer;
  r.summary = "mv " + epochs(f);
  return r;
}

// The SCADANN family: which parts beyond the paper's a variant has.
struct ScadannParts {
  enum class Lengths { paper, short_look_back, short_no_look_back, calibration } lengths = Lengths::paper;
  ScadannStep1 step1 = ScadannStep1::dann;
  bool bn_before_labels = false, bn_after = false, reference = false;
};

MethodResult run_scadann(model::Network& net, const MethodInputs& in, const ScadannParts& parts) {
  const Dataset& source = source_of(in, "scadann");
  const Examples& target = target_of(in, "scadann");
  ScadannConfig c;
  c.scope = in.scope;
  if (in.heuristic) {
    c.heuristic = *in.heuristic;
  } else if (parts.lengths == ScadannParts::Lengths::calibration) {
    CalibrationHolds h;
    c.heuristic = heuristic_from_calibration(source, net, in.hop_s, in.window_s, {}, &h);
    log::debug("scadann: calibration holds {} segments (median of {} runs), lag {}; window {}, longest instability {}, "
               "look-back {} ({} segments)", h.hold, h.runs, h.lag, c.heuristic.window, c.heuristic.max_unstable,
               c.heuristic.look_back ? "on" : "off", c.heuristic.look_back_segments);
  } else if (parts.lengths != ScadannParts::Lengths::paper) {
    // 0.5 s window, 1 s longest kept instability, 0.25 s look-back (or none: streams that switch
    // motion abruptly have no reaction delay to look back over).
    c.heuristic = relabel::stability_config_from_seconds(0.5, 1.0, 0.25, in.hop_s, 0.65,
                                                         parts.lengths == ScadannParts::Lengths::short_look_back);
  } else if (in.scope == Scope::recording) {
    c.heuristic = relabel::StabilityConfig{};  // the reference's training-session protocol: no look-back
  }
  c.dann.fit = fit(c.dann.fit, in, in.resume);
  c.fit = fit(c.fit, in);  // step 3 resumes from step 1's optimiser (scadann())
  c.reference_steps = c.dann.reference_steps = parts.reference || in.reference_steps;
  c.step1 = parts.step1;
  if (c.step1 != ScadannStep1::dann) {
    c.vada.fit = fit(c.vada.fit, in, in.resume);
    c.dirt_t.fit = fit(c.dirt_t.fit, in);
  }
  c.bn_before_labels = parts.bn_before_labels;
  if (in.shifted_bn_prior) c.label_bn = target_bn_config(in);
  const std::vector<Dataset> no_replay;
  ScadannResult s = scadann(net, source, target, in.replay != nullptr ? *in.replay : no_replay, c);
  if (parts.bn_after) adabn(net, target, target_bn_config(in));  // after step 3, or after step 1 when step 3 had too few
  MethodResult r;
  r.pseudo_labels = std::move(s.pseudo_labels);
  r.pseudo_labelled = std::move(s.pseudo_labelled);
  r.optimizer = s.step3.best_epoch >= 0 ? s.step3.optimizer : s.dann.optimizer;
  r.summary = fmt::format("step 1 {}; {} of {} windows pseudo-labelled; step 3 {} with {} replayed sessions",
                          epochs(s.dann), r.pseudo_labelled.size(), target.size(), epochs(s.step3),
                          in.replay != nullptr ? in.replay->size() : 0);
  return r;
}

constexpr ScadannParts cal(ScadannStep1 step1, bool pre, bool post) {
  return {ScadannParts::Lengths::calibration, step1, pre, post, false};
}

using L = ScadannParts::Lengths;
using S1 = ScadannStep1;

const Method table[] = {
    {"adabn", "AdaBN: the batch-norm statistics of every target window", false, true,
     [](model::Network& n, const MethodInputs& in) { return run_adabn(n, in, AdaBnMode::full_target); }},
    {"adabn-last-batch", "AdaBN as the reference ran it: 5 epochs of train-mode passes (~ the last batch's statistics)",
     false, true, [](model::Network& n, const MethodInputs& in) { return run_adabn(n, in, AdaBnMode::last_batch); }},
    {"dann", "DANN: a domain head behind gradient reversal, one step per source and target batch", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_dann(n, in, false); }},
    {"dann-reference", "DANN with the reference's two Adam steps per iteration", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_dann(n, in, true); }},
    {"vada", "VADA: DANN + virtual adversarial training + target conditional entropy", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_vada(n, in, false); }},
    {"dirt-t", "VADA, then DIRT-T on the target alone (teacher KL + VAT + entropy)", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_vada(n, in, true); }},
    {"mv", "multiple votes: pseudo-labels from the median softmax over +-1 s, then supervised training", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_mv(n, in); }},
    {"scadann", "SCADANN as published: dann, stability-heuristic pseudo-labels, dann-style training on them", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, {}); }},
    {"scadann-reference", "SCADANN with the reference's two Adam steps per iteration", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, {L::paper, S1::dann, false, false, true}); }},
    {"scadann-short", "SCADANN with lengths for 1.5 s gestures (0.5 s window, 1 s instability, 0.25 s look-back)", true,
     false, [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, {L::short_look_back}); }},
    {"scadann-short-no-look-back", "scadann-short without the look-back", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, {L::short_no_look_back}); }},
    {"scadann-bn",
     "SCADANN with the heuristic's lengths from the calibration session and the target's batch-norm statistics "
     "before step 2 and after step 3 (the loop's default)",
     true, true, [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, cal(S1::dann, true, true)); }},
    {"scadann-cal", "SCADANN with the heuristic's lengths from the calibration session", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, cal(S1::dann, false, false)); }},
    {"scadann-cal-bn-pre", "scadann-cal with the target's batch-norm statistics before step 2", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, cal(S1::dann, true, false)); }},
    {"scadann-cal-bn-post", "scadann-cal with the target's batch-norm statistics after step 3", true, true,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, cal(S1::dann, false, true)); }},
    {"scadann-cal-vada-bn", "scadann-bn with VADA as step 1", true, true,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, cal(S1::vada, true, true)); }},
    {"scadann-cal-dirt-t", "scadann-cal with VADA + DIRT-T as step 1", true, false,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, cal(S1::vada_dirt_t, false, false)); }},
    {"scadann-cal-dirt-t-bn", "scadann-bn with VADA + DIRT-T as step 1", true, true,
     [](model::Network& n, const MethodInputs& in) { return run_scadann(n, in, cal(S1::vada_dirt_t, true, true)); }},
};

}  // namespace

std::span<const Method> methods() { return table; }

std::string method_list() {
  std::string s;
  for (const Method& m : table) s += (s.empty() ? "" : ", ") + std::string(m.name);
  return s;
}

const Method& find_method(std::string_view name) {
  for (const Method& m : table)
    if (m.name == name) return m;
  throw Error(Exit::usage, "method {} is not one of {}", name, method_list());
}

}  // namespace myoflow::adapt
