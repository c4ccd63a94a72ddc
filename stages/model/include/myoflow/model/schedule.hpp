#pragma once
// Training schedule: the learning-rate plateau rule, early stopping, and seeded shuffling.
//
// ReduceLROnPlateau is torch.optim.lr_scheduler.ReduceLROnPlateau in mode "min" with
// threshold_mode "rel", step(metric) once per epoch:
//
//   better   = metric < best * (1 - threshold)        (best starts at +inf; NaN is never better)
//   if better: best = metric, bad = 0  else bad += 1
//   if cooldown_left > 0: cooldown_left -= 1, bad = 0
//   if bad > patience: new = max(lr * factor, min_lr); if lr - new > eps: lr = new;
//                      cooldown_left = cooldown, bad = 0
//
// so with patience 5 the lr drops on the 6th consecutive epoch without improvement. Defaults:
// the reference's factor 0.2 and patience 5, PyTorch's threshold 1e-4, cooldown 0, min_lr 0,
// eps 1e-8. The caller passes lr() to the optimiser (Adam::set_lr).
//
// EarlyStopping: step(loss) once per epoch (epochs counted 0, 1, ... by the calls); an epoch
// improves when loss < best - min_delta (best starts at +inf), and step() returns true (stop)
// once `patience` epochs in a row have not improved. best_epoch() is the index of the last
// improving epoch (the weights to keep), -1 before any.
//
// shuffle(): Fisher-Yates from the last element down, j drawn uniformly in [0, i] from
// std::mt19937_64 by rejection (not std::uniform_int_distribution, whose algorithm is the
// standard library's own), so a seed gives the same permutation on every platform.
// split_indices(): shuffles 0..n-1 with the seed, takes the first round(fraction * n) as the
// validation set and the rest as the training set, each returned in ascending order.

#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

namespace myoflow::model {

struct PlateauConfig {
  double factor = 0.2;
  int patience = 5;
  double threshold = 1e-4;
  int cooldown = 0;
  double min_lr = 0.0;
  double eps = 1e-8;
};

class ReduceLROnPlateau {
 public:
  /// Throws Error(usage) for lr <= 0, factor outside (0, 1), patience, cooldown, threshold,
  /// min_lr or eps negative.
  explicit ReduceLROnPlateau(double lr, const PlateauConfig& cfg = {});

  /// One epoch's metric; returns true when the learning rate was reduced.
  bool step(double metric) noexcept;
  double lr() const noexcept { return lr_; }
  double best() const noexcept { return best_; }
  int bad_epochs() const noexcept { return bad_; }
  const PlateauConfig& config() const noexcept { return cfg_; }

 private:
  PlateauConfig cfg_;
  double lr_;
  double best_;
  int bad_ = 0;
  int cooldown_left_ = 0;
};

class EarlyStopping {
 public:
  /// Throws Error(usage) for patience < 1 or min_delta < 0.
  explicit EarlyStopping(int patience = 10, double min_delta = 0.0);

  /// One epoch's validation loss; returns true when training should stop.
  bool step(double loss) noexcept;
  /// True once step() has returned true.
  bool stopped() const noexcept { return stopped_; }
  /// The last improving epoch (0-based), -1 before any.
  std::int64_t best_epoch() const noexcept { return best_epoch_; }
  double best() const noexcept { return best_; }
  /// Epochs seen so far.
  std::int64_t epochs() const noexcept { return epoch_; }

 private:
  int patience_;
  double min_delta_;
  double best_;
  std::int64_t best_epoch_ = -1;
  std::int64_t epoch_ = 0;
  bool stopped_ = false;
};

/// Uniform integer in [0, bound) from rng, the same on every platform; bound must be > 0.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound) noexcept;

/// Fisher-Yates shuffle of `indices` in place, drawing from rng (no allocation).
void shuffle(std::span<std::size_t> indices, std::mt19937_64& rng) noexcept;
/// The same with a fresh std::mt19937_64(seed).
void shuffle(std::span<std::size_t> indices, std::uint64_t seed) noexcept;

struct IndexSplit {
  std::vector<std::size_t> train, validation;
};

/// Seeded split of 0..n-1; throws Error(usage) for a fraction outside [0, 1].
IndexSplit split_indices(std::size_t n, double validation_fraction, std::uint64_t seed);

}  // namespace myoflow::model
