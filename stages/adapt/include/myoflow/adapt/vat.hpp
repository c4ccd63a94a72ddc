#pragma once
// Virtual adversarial training (Miyato et al. 2018), the smoothness term of VADA and DIRT-T, as
// the reference's VATLoss computes it (reference notes section 7.1):
//
//   d ~ N(0, I), d <- xi * d / ||d||              (L2 norm per example, over its whole input)
//   repeat power_iterations times:
//     g = d/dd mean_b KL(p || softmax f(x + d))   (train mode; p = softmax f(x), held fixed)
//     d <- xi * g / ||g||
//   r_adv = eps * g / ||g||
//   VAT = mean_b KL(p || softmax f(x + r_adv))    (back-propagated into the parameters)
//
// xi = 0.1, eps = 1.0, one power iteration. Norms get +1e-8 as the reference's l2-normalise.
// Each call runs 1 + power_iterations train-mode forwards, which also move the batch-norm
// running statistics, as in the reference.
//
// Noise: Box-Muller on std::mt19937_64 draws (not std::normal_distribution, whose algorithm
// is the library's own), so a seed gives the same perturbations everywhere. Buffers are sized
// at construction; backward() does not allocate.

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "myoflow/model/network.hpp"

namespace myoflow::adapt {

struct VatConfig {
  double xi = 0.1;
  double eps = 1.0;
  int power_iterations = 1;
};

class Vat {
 public:
  Vat(std::size_t max_batch, std::size_t input_size, std::size_t classes, const VatConfig& cfg, std::uint64_t seed);

  /// x: the batch (batch, input_size); clean: softmax f(x) of that batch, (batch, classes),
  /// computed before (the caller's own forward). Adds weight * dVAT/dparameters to the network's
  /// gradients and returns the VAT value (unweighted). The network's last forward is then the
  /// one at x + r_adv. Throws Error(usage) for a batch larger than max_batch.
  double backward(model::Network& net, const float* x, std::size_t batch, const float* clean, double weight);

 private:
  void normalise_rows(std::vector<float>& v, std::size_t batch, double scale) const;

  VatConfig cfg_;
  std::size_t max_batch_, in_, k_;
  std::mt19937_64 rng_;
  std::vector<float> d_, xd_, g_, tmp_, zero_domain_;
};

}  // namespace myoflow::adapt
