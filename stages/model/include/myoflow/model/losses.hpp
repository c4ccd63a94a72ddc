#pragma once
// Standalone losses on logits, each with its gradient with respect to the logits (the building
// blocks of VADA / DIRT-T beside Network::backward's cross-entropy):
//
//   softmax_cross_entropy  L = mean_r [ -log softmax(z_r)[y_r] ]         dL/dz = (q - onehot(y)) / rows
//   kl_divergence          L = mean_r sum_k p_rk (log p_rk - log q_rk)   dL/dz = (q * sum_k p_rk - p) / rows
//   conditional_entropy    L = mean_r [ -sum_k q_rk log q_rk ]           dL/dz = -q (log q + H_r) / rows
//
// with q = softmax(z) per row (max-subtracted, so finite for any finite logits). The mean over the
// batch matches PyTorch's reduction "mean" for cross-entropy and "batchmean" for KLDivLoss; in the
// KL, 0 * log 0 = 0 (PyTorch's xlogy), so p may hold zeros.
//
// Layout: row-major (rows x classes) floats; rows = logits.size() / classes. Accumulation in
// double, gradients written (not added) as float into the caller's span, which must have
// logits.size() elements and must not alias the inputs. No allocation. Throws Error(usage) for
// classes == 0, a size that is not rows x classes, a gradient span of another size, or a label
// outside [0, classes); rows == 0 gives 0 and writes nothing.

#include <cstddef>
#include <span>

namespace myoflow::model {

/// Mean cross-entropy of softmax(logits) against integer labels (one per row).
double softmax_cross_entropy(std::span<const float> logits, std::size_t classes, std::span<const int> labels,
                             std::span<float> grad);

/// Mean over rows of KL(p || softmax(logits)); `target` (p) has the logits' shape, rows of
/// probabilities (not checked to sum to 1: the gradient uses sum_k p_rk as it is).
double kl_divergence(std::span<const float> target, std::span<const float> logits, std::size_t classes,
                     std::span<float> grad);

/// Mean over rows of the entropy of softmax(logits) (in nats).
double conditional_entropy(std::span<const float> logits, std::size_t classes, std::span<float> grad);

}  // namespace myoflow::model
