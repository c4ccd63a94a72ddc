#pragma once
// Batch normalisation over the channel axis, PyTorch's BatchNorm1d on (batch, features) and
// BatchNorm2d on NCHW: one class, because on an NHWC tensor (tensor.hpp) both normalise the
// columns of the (rows = n*h*w) x c matrix.
//
//   train: mean, var = the batch's per-channel mean and biased variance over all rows
//          y = (x - mean) / sqrt(var + eps) * gamma + beta
//          running_mean = (1 - momentum) * running_mean + momentum * mean
//          running_var  = (1 - momentum) * running_var  + momentum * var * rows / (rows - 1)
//          num_batches_tracked += 1
//   eval:  y = (x - running_mean) / sqrt(running_var + eps) * gamma + beta
//
// Momentum convention: PyTorch's, `momentum` is the weight of the NEW batch statistic. The
// reference code passes momentum = 0.99 (a Keras value carried over, reference notes section 2),
// so after one train-mode forward the running statistics are 0.99 of that batch's statistics
// plus 0.01 of the old ones. eps = 1e-3. Statistics are accumulated in double.
//
// Tensors (PyTorch names and layout, all (c)): parameters "weight" (gamma, starts at 1) and
// "bias" (beta, 0); buffers "running_mean" (0), "running_var" (1), "num_batches_tracked"
// (int64 scalar, 0).
//
// Backward (train mode only, after a train forward): with x_hat() (the normalised input, rows x c)
// and inv_std() (1 / sqrt(var + eps), c) of the last train forward, N = rows,
//   dgamma = sum dY * x_hat,  dbeta = sum dY   (added to the gradient buffers, sums in double)
//   dX = gamma * inv_std / N * (N dY - sum dY - x_hat * sum(dY * x_hat))
//
// A train-mode forward needs at least 2 rows (PyTorch refuses 1 value per channel too).
// Allocation: only for a batch larger than any reserved or seen before. Not thread-safe.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "myoflow/model/named_tensor.hpp"
#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

struct BatchNormConfig {
  std::size_t channels = 1;
  double eps = 1e-3;
  double momentum = 0.99;  // PyTorch convention: weight of the new batch statistic
};

class BatchNorm {
 public:
  /// Throws Error(usage) for no channel, eps <= 0 or momentum outside [0, 1].
  explicit BatchNorm(const BatchNormConfig& cfg);

  const BatchNormConfig& config() const noexcept { return cfg_; }
  /// Weight of the new batch statistic from now on (AdaBN over a whole set uses 1); throws
  /// Error(usage) outside [0, 1].
  void set_momentum(double momentum);
  void reserve(std::size_t max_rows);
  /// in.dims.c must be channels. Train mode with fewer than 2 rows throws Error(usage).
  ConstTensorView forward(ConstTensorView in, Mode mode);

  /// dy: dL/d output of the last train forward (same dims). Adds dgamma, dbeta and returns
  /// dL/d input, valid until the next backward.
  ConstTensorView backward(ConstTensorView dy);

  void parameters_changed() noexcept { stale_ = true; }
  /// gamma = 1, beta = 0, running_mean = 0, running_var = 1, num_batches_tracked = 0.
  void reset() noexcept;
  void collect(const std::string& prefix, std::vector<TensorRef>& out);
  std::size_t parameter_count() const noexcept { return 2 * cfg_.channels; }

  const float* running_mean() const noexcept { return running_mean_.data(); }
  const float* running_var() const noexcept { return running_var_.data(); }
  std::int64_t num_batches_tracked() const noexcept { return num_batches_tracked_; }
  ConstTensorView x_hat() const noexcept { return x_hat_.view(); }
  const std::vector<float>& inv_std() const noexcept { return inv_std_; }

 private:
  void prepare_eval();

  BatchNormConfig cfg_;
  std::vector<float> gamma_, beta_;               // (c) parameters
  std::vector<float> running_mean_, running_var_;  // (c) buffers
  std::int64_t num_batches_tracked_ = 0;           // buffer
  std::vector<float> scale_, shift_;               // (c) eval: y = x * scale + shift
  std::vector<double> sum_, sq_;                   // (c) train scratch
  std::vector<float> mean_, inv_std_;              // (c) statistics of the last train forward
  Tensor x_hat_;                                   // (rows, c) last train forward, for backward
  Tensor out_;                                     // (rows, c), same NHWC dims as the input
  std::vector<float> gamma_grad_, beta_grad_;      // (c)
  Tensor dx_;                                      // same dims as the input
  bool stale_ = true;                              // scale_/shift_ must be recomputed
};

}  // namespace myoflow::model
