#pragma once
// The one table of adaptation methods, by name, as features/builtins.cpp is for feature sets.
// The adapt stage, `myoflow adapt` and `myoflow eval` all resolve a method here, once, and run
// it through the same function, so that a name means the same computation everywhere.
//
// A method takes a network trained on the labelled source and the unlabelled windows of a new
// session and leaves the adapted network in `net`. No entry can read a target label: the
// target is `const Examples&`. (`myoflow eval`'s references `none` and `recalibration` are not
// methods: one changes nothing, the other is supervised.) What each computes: methods.hpp and
// docs/adaptation.md.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/adapt/train.hpp"
#include "myoflow/model/adam.hpp"
#include "myoflow/model/network.hpp"
#include "myoflow/relabel/stability.hpp"

namespace myoflow::adapt {

/// What the caller may change of a method's training; zero (or empty) keeps the method's own.
struct FitOverrides {
  double lr = 0;
  std::size_t batch = 0;
  int max_epochs = 0;
  int patience = 0;
  std::uint64_t seed = 1;
  ProgressFn progress;
};

struct MethodInputs {
  const Dataset* source = nullptr;    // the labelled source; required where Method::needs_source
  const Examples* target = nullptr;   // the new session's windows, never its labels
  const std::vector<Dataset>* replay = nullptr;  // scadann*: earlier sessions' pseudo-labelled windows
  std::shared_ptr<const model::AdamState> resume;  // the source training's optimiser (null: a fresh one)
  FitOverrides fit;
  Scope scope = Scope::session;
  // scadann*: the stability heuristic's lengths. Unset: each variant's own rule (scadann: the
  // paper's with look-back, none per recording; scadann-bn: from the calibration session).
  std::optional<relabel::StabilityConfig> heuristic;
  double hop_s = 0.05, window_s = 0.15;  // of the windows: the rules in seconds need them
  // The target batch-norm steps (adabn, the -bn variants' last step) move the statistics this
  // share of the way from the model's own to the target's (1: AdaBN; online_adapter.hpp shrinks).
  double bn_weight = 1.0;
  // With bn_weight < 1, those steps start from the source moved by the target's class-matched
  // offset (AdaBnConfig::shifted_from), and scadann-bn's statistics before step 2 are shrunk
  // the same way; false: from the model's own, and step 2's are the target's alone.
  bool shifted_bn_prior = false;
  bool reference_steps = false;  // dann, scadann: the authors' two Adam steps per iteration
};

struct MethodResult {
  std::vector<std::int32_t> pseudo_labels;  // per target window (class index, -1 dropped); empty if none made
  Dataset pseudo_labelled;                  // scadann*: the kept windows with their labels (replay for later)
  model::AdamState optimizer;               // at the best epoch of the last phase; empty if none trained
  std::string summary;                      // one line: what ran, how long
};

using MethodFn = MethodResult (*)(model::Network& net, const MethodInputs& in);

struct Method {
  std::string_view name;
  std::string_view description;
  bool needs_source;  // reads the labelled source (all but adabn*)
  bool ends_with_bn;  // its last step sets the target's batch-norm statistics itself
  MethodFn run;
};

/// Every method, in the order tables list them.
std::span<const Method> methods();
/// The entry called `name`; Error(usage) naming every method if there is none.
const Method& find_method(std::string_view name);
/// "adabn, adabn-last-batch, ...": for usage texts.
std::string method_list();

}  // namespace myoflow::adapt
