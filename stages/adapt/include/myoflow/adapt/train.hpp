#pragma once
// The training loop every method shares, and supervised training itself (the "calibration" on
// a labelled session, and "recalibration": the same from a model that already holds weights).
//
// One epoch = one pass over shuffled mini-batches (drop_last, as the reference loaders). After
// each epoch an eval-mode validation loss steps ReduceLROnPlateau (x0.2 after 5 bad epochs) and
// early stopping; the weights of the best epoch are restored at the end (reference notes
// section 5: improvement means val + 1e-8 < best, and it stops 11 epochs after the best one).
// Optimiser: Adam, betas (0.5, 0.999); fresh, or resumed from the state a checkpoint kept (the
// reference adapts from the Adam moments and the cut learning rate of its source model: a fresh
// Adam's first steps move every weight by ~lr and wreck a trained network's batch statistics).
//
// Determinism: shuffling, splits, dropout masks and VAT noise all come from seeded
// std::mt19937_64 streams, and the kernels are single-threaded, so a seed gives the same model
// bit for bit. Allocation: buffers are sized before the first epoch; nothing per batch.
// Errors: Error(Exit::data) for bad data (non-finite value, label out of range, too few
// windows for one batch), Error(Exit::usage) for bad parameters.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <limits>
#include <string>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/model/adam.hpp"
#include "myoflow/model/network.hpp"
#include "myoflow/model/schedule.hpp"

namespace myoflow::adapt {

/// What the loop reports after every epoch (progress bars, JSON logs).
struct Progress {
  std::string phase;           // "supervised", "dann", "scadann step 3", ...
  int epoch = 0;               // 0-based
  int max_epochs = 0;
  double train_loss = 0;       // mean over the epoch's batches
  double val_loss = 0;         // the stopping metric (validation CE, or DIRT-T's entropy)
  double val_accuracy = -1;    // on the validation split when it has labels, else -1
  double lr = 0;
  double elapsed_s = 0;        // since the phase began
  bool improved = false;
};
using ProgressFn = std::function<void(const Progress&)>;

struct FitConfig {
  double lr = 0;               // 0: the architecture's reference rate (default_lr())
  std::size_t batch = 128;
  int max_epochs = 500;
  int patience = 10;           // early stopping (stops 11 epochs after the best, as the reference)
  model::PlateauConfig plateau;  // factor 0.2, patience 5
  double validation_fraction = 0.1;
  std::uint64_t seed = 1;
  ProgressFn progress;         // may be empty
  /// Adam's state to resume from (moments, step and learning rate), as the reference does when
  /// it adapts a checkpoint; null: a fresh optimiser. An lr > 0 above still overrides its rate.
  std::shared_ptr<const model::AdamState> resume;
};

/// FitConfig with another batch size and validation fraction (each method's reference values).
inline FitConfig fit_config(std::size_t batch, double validation_fraction = 0.1) {
  FitConfig c;
  c.batch = batch;
  c.validation_fraction = validation_fraction;
  return c;
}

struct FitResult {
  int epochs = 0;              // epochs run
  int best_epoch = -1;         // whose weights the network holds now
  double best_val = std::numeric_limits<double>::infinity();
  double seconds = 0;
  model::AdamState optimizer;  // at the best epoch: what a checkpoint keeps to resume from
};

/// The optimiser state beside a model file, `<model>.adam` (Adam's moments are 2x the
/// parameters: kept out of the model file, which must fit one ModelUpdate). save writes it;
/// load returns null when there is none.
void save_optimizer(const std::string& model_path, const model::AdamState& s);
std::shared_ptr<const model::AdamState> load_optimizer(const std::string& model_path);

/// The reference's learning rate for an architecture ("tsd-dnn" 0.002515, else 0.001316).
double default_lr(const std::string& architecture);

/// Supervised training on labelled windows: a seeded validation_fraction split for stopping,
/// cross-entropy on the gesture head (the domain head is left alone). Warm-starts from whatever
/// weights `net` holds, so calling it on a trained model is recalibration.
FitResult train_supervised(model::Network& net, const Dataset& labelled, const FitConfig& cfg);

/// Eval-mode mean cross-entropy and accuracy of a network on labelled windows, and the
/// confusion matrix behind the accuracy.
struct Evaluation {
  double loss = 0;
  double accuracy = 0;
  std::size_t n = 0;
  std::vector<std::uint64_t> confusion;  // n_classes x n_classes, [label * n_classes + argmax]
};
Evaluation evaluate(model::Network& net, const Dataset& d);

}  // namespace myoflow::adapt
