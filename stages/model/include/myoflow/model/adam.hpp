#pragma once
// Adam (Kingma & Ba 2015) over every parameter of a Network, with PyTorch's update rule
// (torch.optim.Adam, no weight decay, no amsgrad), step t = 1, 2, ...:
//
//   m = beta1 * m + (1 - beta1) * g
//   v = beta2 * v + (1 - beta2) * g^2
//   p -= (lr / (1 - beta1^t)) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
//
// g is the network's gradient buffer of that parameter (Network::gradient), m and v start at 0
// (a fresh optimiser). Defaults are the reference's: betas (0.5, 0.999), eps 1e-8. Elements
// are updated in float32 (as PyTorch on float32 tensors), the bias corrections in double.
//
// The optimiser keeps views of the network's parameter and gradient buffers: the network must
// outlive it and must not be moved. step() does not allocate. Not thread-safe.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "myoflow/model/network.hpp"

namespace myoflow::model {

struct AdamConfig {
  double lr = 1e-3;
  double beta1 = 0.5;
  double beta2 = 0.999;
  double eps = 1e-8;
};

/// Everything Adam carries from step to step: what a checkpoint keeps so that training resumes
/// where it stopped (the reference's adaptation methods start from the Adam state, and the
/// learning rate, of the model they adapt). m and v: every parameter's moments concatenated in
/// Network::parameter_names() order.
struct AdamState {
  double lr = 0;
  std::int64_t step = 0;
  std::vector<float> m, v;
};

class Adam {
 public:
  /// Throws Error(usage) for lr <= 0, betas outside [0, 1) or eps < 0.
  Adam(Network& net, const AdamConfig& cfg = {});

  const AdamConfig& config() const noexcept { return cfg_; }
  /// Changes the learning rate (ReduceLROnPlateau); the moments are kept.
  void set_lr(double lr);
  std::int64_t steps() const noexcept { return t_; }
  /// One update of every parameter from its current gradient; then the network's cached
  /// weights are invalidated (Network::parameters_changed()).
  void step();
  AdamState state() const;
  /// Resumes from a state of an optimiser over the same network layout (lr included); throws
  /// Error(usage) when the moment counts differ or lr <= 0.
  void set_state(const AdamState& s);
  /// Network::zero_grad() without building names (no allocation).
  void zero_grad() noexcept;

 private:
  struct Slot {
    std::span<float> param, grad;
    std::vector<float> m, v;
  };
  Network* net_;
  AdamConfig cfg_;
  std::vector<Slot> slots_;
  std::int64_t t_ = 0;
};

}  // namespace myoflow::model
