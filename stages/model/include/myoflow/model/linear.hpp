#pragma once
// Fully connected layer as PyTorch's nn.Linear: y = x W^T + b, optionally weight-normalised
// (weight_norm.hpp; the TSD DNN's blocks) or plain (both networks' heads).
//
// Shapes: input (rows, in_features) -> output (rows, out_features), rows = n*h*w of an NHWC
// tensor (dense data: h = w = 1). Parameters in PyTorch layout: "weight" (out, in), or
// "weight_g" (out, 1) + "weight_v" (out, in) with weight norm, and "bias" (out).
//
// How: one GEMM against W^T [in][out], packed once per weight change (gemm.hpp), so a batch
// gives bit-identical rows to single examples.
//
// Backward: the network keeps each layer's input (the previous layer's output buffer);
// backward(X, dY) adds dW = dY^T X (gemm.hpp; weight_norm.hpp's rule in double under weight
// norm) and db = sum of dY to the gradient buffers (sums in double), and returns
// dX = dY W with the effective weight of the last forward.
//
// Allocation: forward() allocates only for a batch larger than any reserved or seen before.
// Not thread-safe; one instance per thread.

#include <cstddef>
#include <random>
#include <string>
#include <vector>

#include "myoflow/model/named_tensor.hpp"
#include "myoflow/model/tensor.hpp"
#include "myoflow/model/weight_norm.hpp"

namespace myoflow::model {

struct LinearConfig {
  std::size_t in_features = 1;
  std::size_t out_features = 1;
  bool weight_norm = false;  // parameters weight_g + weight_v instead of weight
  bool bias = true;
};

class Linear {
 public:
  /// Throws Error(usage) for a zero extent.
  explicit Linear(const LinearConfig& cfg);

  const LinearConfig& config() const noexcept { return cfg_; }
  void reserve(std::size_t max_rows);
  /// in.dims.c must be in_features. Returns a view of this layer's output, (n, h, w, out),
  /// valid until the next forward. Train mode recomputes the effective weight first.
  ConstTensorView forward(ConstTensorView in, Mode mode);

  /// in: this layer's input of the last forward, dy: dL/d output (same rows). Adds to the
  /// parameter gradients and returns dL/d input, valid until the next backward (an empty view,
  /// not computed, when input_gradient is false).
  ConstTensorView backward(ConstTensorView in, ConstTensorView dy, bool input_gradient = true);

  void parameters_changed() noexcept { stale_ = true; }
  /// PyTorch's default: v (or weight) and bias ~ U(-1/sqrt(in), 1/sqrt(in)), g = ||v||.
  void initialise(std::mt19937_64& rng);
  void collect(const std::string& prefix, std::vector<TensorRef>& out);
  /// Effective weight (out, in) from the current parameters.
  const std::vector<float>& effective_weight();
  std::size_t parameter_count() const noexcept;

 private:
  void prepare();

  LinearConfig cfg_;
  WeightNorm wn_;              // g, v when cfg_.weight_norm
  std::vector<float> weight_;  // (out, in): the parameter, or the effective weight under weight norm
  std::vector<float> bias_;    // (out)
  std::vector<float> packed_;  // W^T, [in][out]
  Tensor out_;                 // (rows, out)
  std::vector<float> weight_grad_;  // (out, in) without weight norm
  std::vector<float> bias_grad_;    // (out)
  std::vector<double> gw_;          // (out, in) backward scratch: dL/d effective weight
  std::vector<float> gwf_;          // the same from the float GEMM
  std::vector<float> dyt_;          // dL/dY transposed, (out, rows)
  std::vector<double> bsum_;        // (out) backward scratch: dL/d bias of this batch
  Tensor dx_;                       // (rows, in)
  bool stale_ = true;
};

}  // namespace myoflow::model
