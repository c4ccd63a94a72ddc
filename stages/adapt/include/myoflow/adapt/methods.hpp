#pragma once
// The unsupervised adaptation methods of the SCADANN paper, as a library: each takes a network
// trained on labelled source data (train.hpp) and the unlabelled windows of a new session, and
// leaves the adapted network in `net`. What each computes, and where it departs from the
// authors' code on purpose, is in docs/adaptation.md; in short:
//
//   adabn    batch-norm statistics re-estimated on the target: the exact statistics of the whole
//            target set (AdaBN as published), or the reference's 5 epochs of train-mode
//            passes, whose running statistics are ~ those of the last batch (what the paper measured)
//   dann     domain head behind gradient reversal; each iteration a source and a target batch,
//            one step on CE(gesture, source) + 0.1 * mean CE(domain); or the reference's two
//            Adam steps per iteration without zeroing in between (reference_steps)
//   vada     dann + VAT on source (1) and target (1e-2) + target conditional entropy (1e-2), the
//            target losses really back-propagated (the reference never does, notes section 7.2)
//   dirt_t   from a VADA model, target only: KL to a teacher (the model of the previous round,
//            refreshed every 5 epochs, beta 1e-2) + VAT (1e-2) + conditional entropy (1e-2);
//            stops on the epoch-mean entropy
//   mv       pseudo-labels by multiple votes (median softmax over +-1 s) from the source model,
//            then supervised training on source + pseudo-labelled target (80/20 split)
//   scadann  step 1 dann; step 2 pseudo-labels from the adapted model through the stability
//            heuristic (stages/relabel); step 3 dann-style training on labelled source +
//            pseudo-labels of earlier sessions (replay) and the current session's pseudo-labels,
//            early stopping on held-out pseudo-labels
//   scadann-bn  scadann with the heuristic's lengths from the labelled calibration session
//            (heuristic_rule.hpp) and the target's batch-norm statistics before step 2 labels it
//            and after step 3 (bn_before_labels, bn_after): the loop's default (docs/adaptation.md)
//
// Hyper-parameters default to the paper's (and reference's) values; every one is a field.
// Targets are `const Examples&`: no method can read a target label. All methods are
// deterministic for a seed (train.hpp). Errors as in train.hpp.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/adapt/train.hpp"
#include "myoflow/adapt/vat.hpp"
#include "myoflow/model/network.hpp"
#include "myoflow/relabel/stability.hpp"

namespace myoflow::adapt {

/// The evaluation-session heuristic: the defaults (theta 0.65) with look-back on.
inline relabel::StabilityConfig with_look_back() {
  relabel::StabilityConfig c;
  c.look_back = true;
  return c;
}

// ---- AdaBN ----
enum class AdaBnMode {
  full_target,  // running statistics = mean and unbiased variance over every target window
  last_batch,   // the reference: `epochs` passes of train-mode batches, momentum 0.99
};
struct AdaBnConfig {
  AdaBnMode mode = AdaBnMode::full_target;
  int epochs = 5;           // last_batch only
  std::size_t batch = 128;  // last_batch only (drop_last, shuffled)
  std::uint64_t seed = 1;
  // full_target only: each layer's running statistics become w * target + (1 - w) * its own
  // (the calibration's), w = target_weight in (0, 1]; 1 is AdaBN. A shrinkage estimate for a
  // target of few windows, whose statistics hold only a few gestures (online_adapter.hpp).
  double target_weight = 1.0;
  // full_target with target_weight < 1: the share 1 - w starts from the statistics of this
  // labelled source moved by the target's class-matched offset (shifted_source below, with the
  // classes `net` predicts before the step) instead of the model's own. Null: the model's own.
  const Dataset* shifted_from = nullptr;
};
void adabn(model::Network& net, const Examples& target, const AdaBnConfig& cfg = {});

/// A new session's offset from the source, estimated class by class, applied to every source
/// window: the target for a short session's batch-norm statistics to shrink towards
/// (online_adapter.hpp). The plain mean of a few seconds is biased towards the few gestures they
/// hold; each target window compared with the source mean of the class predicted for it is not:
///   delta = mean over target windows i of (x_i - m[c_i]),  m[c] = the source mean of class c,
/// and the result is every source window plus delta: the calibration's gesture mix at the
/// session's offset. Log-domain features (TSD) see a change of gain or skin contact as such an
/// offset. predicted: one class per target window, in [0, classes), each one present in the
/// source. Throws Error(usage) for sizes that disagree or a class out of range or absent.
Examples shifted_source(const Dataset& source, const Examples& target, std::span<const std::int32_t> predicted,
                        std::size_t classes);
/// The most probable class of each window under `net` (eval mode).
std::vector<std::int32_t> predicted_classes(model::Network& net, const Examples& windows);

// ---- DANN ----
struct DannConfig {
  FitConfig fit;                 // batch 128; validation: a split of the labelled source
  double domain_weight = 0.1;    // lambda_d: weight of the mean domain cross-entropy
  bool reference_steps = false;  // the authors' two steps per iteration (notes section 6)
};
FitResult dann(model::Network& net, const Dataset& source, const Examples& target, const DannConfig& cfg = {});

// ---- VADA and DIRT-T ----
struct VadaConfig {
  FitConfig fit = fit_config(512);
  double domain_weight = 1e-2;   // lambda_d, on the mean domain cross-entropy
  double source_vat = 1.0;       // lambda_vs
  double target_vat = 1e-2;      // lambda_vt
  double target_entropy = 1e-2;  // lambda_c
  VatConfig vat;
};
FitResult vada(model::Network& net, const Dataset& source, const Examples& target, const VadaConfig& cfg = {});

struct DirtTConfig {
  FitConfig fit = fit_config(512);
  double teacher_weight = 1e-2;  // beta: KL(teacher || student)
  double vat_weight = 1e-2;      // lambda_vt
  double entropy_weight = 1e-2;  // lambda_c
  int teacher_every = 5;         // epochs between teacher refreshes
  VatConfig vat;
};
/// `net` should hold a VADA model of this target. Stops on the target's mean entropy.
FitResult dirt_t(model::Network& net, const Examples& target, const DirtTConfig& cfg = {});

// ---- pseudo-labels: MV and SCADANN ----
enum class Scope {
  session,    // one sequence: the whole session in time order (the evaluation-session protocol)
  recording,  // every recording on its own (the training-session protocol)
};

struct MvConfig {
  FitConfig fit = fit_config(256, 0.2);
  std::size_t half_window = 20;  // segments: +-1 s at a 50 ms hop
  Scope scope = Scope::session;
};
/// Pseudo-labels the target with `net` (the source model) and trains it on source + target.
/// Returns the pseudo-labels (one per target window) in `labels` when it is not null.
FitResult mv(model::Network& net, const Dataset& source, const Examples& target, const MvConfig& cfg = {},
             std::vector<std::int32_t>* labels = nullptr);

/// What trains the model that makes SCADANN's pseudo-labels (step 1).
enum class ScadannStep1 {
  dann,         // the paper's
  vada,         // VADA (DANN + VAT + target conditional entropy)
  vada_dirt_t,  // VADA, then DIRT-T on the target
};

struct ScadannConfig {
  DannConfig dann;                                // step 1
  relabel::StabilityConfig heuristic = with_look_back();  // step 2 (theta 0.65, look-back)
  Scope scope = Scope::session;
  FitConfig fit = fit_config(64, 0.2);  // step 3; validation = pseudo-labels
  double domain_weight = 0.1;
  bool reference_steps = false;                   // step 3's two steps per iteration
  // Parts beyond the paper, each selectable (docs/adaptation.md, "SCADANN with target
  // statistics"); the defaults are the paper's SCADANN.
  ScadannStep1 step1 = ScadannStep1::dann;
  VadaConfig vada;                // step1 vada, vada_dirt_t (its fit.resume: the source optimiser)
  DirtTConfig dirt_t;             // step1 vada_dirt_t (resumes VADA's optimiser)
  bool bn_before_labels = false;  // full-target AdaBN statistics on the step-1 model before step 2
  AdaBnConfig label_bn;           // ... with this config (the default: every target window's, AdaBN)
  bool bn_after = false;          // full-target AdaBN statistics on the final model
};
struct ScadannResult {
  FitResult dann, step3;                    // dann: step 1's (DANN, VADA or DIRT-T)
  std::vector<std::int32_t> pseudo_labels;  // per target window, -1 dropped (from the step-1 model)
  Dataset pseudo_labelled;                  // the kept target windows with their pseudo-labels
};
/// `replay`: earlier sessions already pseudo-labelled (each by its own DANN model, as the
/// reference), trained on as source-side data beside `source`. May be empty.
ScadannResult scadann(model::Network& net, const Dataset& source, const Examples& target,
                      const std::vector<Dataset>& replay = {}, const ScadannConfig& cfg = {});

/// Step 3 alone, on pseudo-labelled target windows (what scadann() runs after steps 1 and 2;
/// cfg.fit.resume is the optimiser to continue, scadann() passes DANN's).
FitResult scadann_step3(model::Network& net, const Dataset& source, const Dataset& pseudo_labelled,
                        const std::vector<Dataset>& replay, const ScadannConfig& cfg);

/// Pseudo-labels of a session from a model (eval mode): the heuristic, per scope.
std::vector<std::int32_t> stability_pseudo_labels(model::Network& net, const Examples& target,
                                                  const relabel::StabilityConfig& cfg, Scope scope);

}  // namespace myoflow::adapt
