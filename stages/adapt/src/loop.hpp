#pragma once
// Private pieces of the training loop shared by the methods: mini-batches, loss-gradient
// buffers, the epoch loop with plateau, early stopping and best-state restore.

#include <cstddef>
#include <algorithm>
#include <cstdint>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/adapt/train.hpp"
#include "myoflow/model/adam.hpp"
#include "myoflow/model/network.hpp"

namespace myoflow::adapt::detail {

/// Shuffled mini-batches over a set of windows, gathered into buffers sized once.
class Batches {
 public:
  /// labels may be null (unlabelled). batch is clamped to the set's size.
  Batches(const Examples& e, const std::vector<std::int32_t>* labels, std::size_t batch, bool drop_last = true);
  void shuffle(std::mt19937_64& rng);
  std::size_t count() const noexcept { return count_; }
  std::size_t batch_size(std::size_t b) const noexcept;
  /// Copies batch b (of the current order) into x() and y().
  void gather(std::size_t b);
  const float* x() const noexcept { return x_.data(); }
  std::span<const int> y() const noexcept { return {y_.data(), size_}; }
  /// Which windows the last gathered batch holds (indices into the set).
  std::span<const std::size_t> indices() const noexcept { return {order_.data() + at_, size_}; }
  std::size_t size() const noexcept { return size_; }  // of the last gathered batch

 private:
  const Examples* e_;
  const std::vector<std::int32_t>* labels_;
  std::vector<std::size_t> order_;
  std::size_t batch_, count_, size_ = 0, at_ = 0;
  std::vector<float> x_;
  std::vector<int> y_;
};

/// One epoch over two sets' batches side by side (each reshuffled, a then b; as many steps as the
/// shorter has batches, as the reference's zip of two loaders): gathers batch i of both, then
/// step() does the work and returns that step's loss. Returns the mean loss.
template <class Step>
double zip_epoch(Batches& a, Batches& b, std::mt19937_64& rng, Step&& step) {
  a.shuffle(rng);
  b.shuffle(rng);
  const std::size_t steps = std::min(a.count(), b.count());
  double total = 0;
  for (std::size_t i = 0; i < steps; ++i) {
    a.gather(i);
    b.gather(i);
    total += step();
  }
  return total / static_cast<double>(std::max<std::size_t>(steps, 1));
}

/// dL/d logits accumulated from several weighted losses on one forward's outputs.
class LossGrads {
 public:
  void reserve(std::size_t batch, std::size_t classes);
  /// Zeroes both buffers for a batch (no allocation within the reserve).
  void reset(std::size_t batch, std::size_t classes);
  double add_gesture_ce(const model::Outputs& o, std::span<const int> labels, double weight);
  double add_domain_ce(const model::Outputs& o, int domain, double weight);
  double add_entropy(const model::Outputs& o, double weight);
  /// weight * KL(target || softmax(gesture logits)).
  double add_kl(const model::Outputs& o, const float* target, double weight);
  std::span<const float> gesture() const noexcept { return g_; }
  std::span<const float> domain() const noexcept { return d_; }

 private:
  std::vector<float> g_, d_, tmp_;
  std::vector<int> domain_labels_;
};

/// Per epoch: train() runs the batches and returns the mean training loss; validate() gives the
/// stopping metric (lower is better) and an accuracy (-1 when there is none).
struct Epoch {
  std::function<double(std::mt19937_64&)> train;
  std::function<Evaluation()> validate;
};

/// The epoch loop: plateau on the metric into adam's lr, early stopping, best-state restore.
FitResult run_epochs(model::Network& net, model::Adam& adam, const FitConfig& cfg, const std::string& phase,
                     const Epoch& epoch);

/// Adam with cfg.lr, or the architecture's reference rate when it is 0; buffers for `batch`;
/// the network's input gradient switched off (network.hpp), since training reads none.
model::Adam make_adam(model::Network& net, const FitConfig& cfg, std::size_t batch);

/// Eval-mode mean entropy of the softmax over a set of windows (DIRT-T's stopping metric).
double mean_entropy(model::Network& net, const Examples& e);

/// Eval-mode softmax of every window, in order: (n, classes) row-major.
std::vector<float> probabilities(model::Network& net, const Examples& e);

/// Throws Error(data) when a set cannot fill one train-mode batch (batch norm needs 2 rows).
void need_windows(const Examples& e, const char* what);

/// Labelled windows split for early stopping: a seeded cfg.validation_fraction of them held out.
struct Split {
  Dataset train, validation;
  /// What the stopping metric is measured on: the held-out part, or (fraction 0) the training set.
  const Dataset& stopping() const noexcept { return validation.size() > 0 ? validation : train; }
};
/// Throws as need_windows (naming `what`) when the training part cannot fill a batch.
Split split_for_stopping(const Dataset& d, const FitConfig& cfg, const char* what);

}  // namespace myoflow::adapt::detail
