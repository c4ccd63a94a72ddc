// AdaBN (Li et al. 2018): batch-norm statistics from the target domain, nothing else trained.
#include <algorithm>
#include <random>

#include "loop.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

void adabn(model::Network& net, const Examples& target, const AdaBnConfig& cfg) {
  check(target, "adabn target");
  detail::need_windows(target, "adabn target");
  const float dropout = net.dropout();
  const double momentum = net.bn_momentum();
  if (cfg.mode == AdaBnMode::full_target) {
    // One train-mode forward of the whole set with momentum 1 and no dropout: every layer is
    // normalised with, and stores, the statistics of all target windows given the layers below
    // already normalised the same way -- the exact AdaBN statistics, in one pass.
    if (!(cfg.target_weight > 0.0 && cfg.target_weight <= 1.0))
      throw Error(Exit::usage, "adabn: target_weight {} must lie in (0, 1]", cfg.target_weight);
    net.set_dropout(0.0f);
    if (cfg.shifted_from != nullptr && cfg.target_weight < 1.0) {
      // The share the target's own statistics do not get starts from the source at its offset.
      const Examples moved = shifted_source(*cfg.shifted_from, target, predicted_classes(net, target), net.n_classes());
      net.set_bn_momentum(1.0);
      net.forward(moved.x.data(), moved.size(), model::Mode::train);
    }
    net.set_bn_momentum(cfg.target_weight);  // PyTorch's convention: new = (1 - m) old + m batch
    net.forward(target.x.data(), target.size(), model::Mode::train);
  } else {
    // The reference: forward passes in train mode, dropout on, over shuffled full batches; with
    // momentum 0.99 the running statistics end ~ those of the last batch (notes section 8).
    if (cfg.epochs < 1) throw Error(Exit::usage, "adabn: epochs {} must be at least 1", cfg.epochs);
    std::mt19937_64 rng(cfg.seed);
    detail::Batches batches(target, nullptr, cfg.batch);
    net.reserve(batches.batch_size(0));
    for (int e = 0; e < cfg.epochs; ++e) {
      batches.shuffle(rng);
      for (std::size_t b = 0; b < batches.count(); ++b) {
        batches.gather(b);
        net.forward(batches.x(), batches.size(), model::Mode::train);
      }
    }
  }
  net.set_dropout(dropout);
  net.set_bn_momentum(momentum);
  net.parameters_changed();
}

}  // namespace myoflow::adapt
