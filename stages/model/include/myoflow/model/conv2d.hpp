#pragma once
// 2-d convolution as PyTorch's nn.Conv2d computes it: cross-correlation, stride 1, no padding,
// dilation 1, optional bias and optional weight normalisation (weight_norm.hpp):
//
//   y[i][y0][x0][o] = b[o] + sum_{c, u, t} w[o][c][u][t] * x[i][y0 + u][x0 + t][c]
//
// Shapes: input NHWC (n, in_h, in_w, in_channels) -> output NHWC (n, in_h - kh + 1,
// in_w - kw + 1, out_channels) (tensor.hpp). Parameters in PyTorch layout (named_tensor.hpp):
// "weight" (out, in, kh, kw), or "weight_g" (out, 1, 1, 1) + "weight_v" (out, in, kh, kw) with
// weight norm, and "bias" (out).
//
// How: im2col then GEMM, C[n*oh*ow][out] = col[n*oh*ow][kh*kw*in] * W^T, with the im2col
// index (u*kw + t)*in + c, and W^T packed once per weight change. im2col is done a few examples
// at a time (about 256 KiB of rows), so that its rows are read from L2 rather than memory; the
// chunks are shared between the training threads (threads.hpp). When the kernel covers the whole
// input (a 1x1 output) the input already is the im2col matrix and is used as it is.
//
// Backward: backward(X, dY) adds dW = dY^T col (im2col again, chunk by chunk, each element's FMA
// chain going on over the chunks in order: the bits of one product over all rows; then
// weight_norm.hpp's rule in double under weight norm) and db = sum of dY to the gradient
// buffers, and returns dX = col2im(dY W) (W the effective weight of the last forward).
//
// Allocation: forward() allocates only for a batch larger than any reserved or seen before.
// Not thread-safe; one instance per thread.

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "myoflow/model/named_tensor.hpp"
#include "myoflow/model/tensor.hpp"
#include "myoflow/model/weight_norm.hpp"

namespace myoflow::model {

struct Conv2dConfig {
  std::size_t in_channels = 1;
  std::size_t out_channels = 1;
  std::size_t kernel_h = 1;  // over the input's height (the spectrogram's electrodes)
  std::size_t kernel_w = 1;  // over the input's width (frequency bins)
  bool weight_norm = true;   // parameters weight_g + weight_v instead of weight
  bool bias = true;
};

class Conv2d {
 public:
  /// Throws Error(usage) for a zero extent or a kernel larger than the input.
  Conv2d(const Conv2dConfig& cfg, std::size_t in_h, std::size_t in_w);

  const Conv2dConfig& config() const noexcept { return cfg_; }
  Dims output_dims(std::size_t batch) const noexcept { return {batch, out_h_, out_w_, cfg_.out_channels}; }
  Dims input_dims(std::size_t batch) const noexcept { return {batch, in_h_, in_w_, cfg_.in_channels}; }

  /// Preallocates for batches up to max_batch.
  void reserve(std::size_t max_batch);
  /// in must have input_dims(n). Returns a view of this layer's output buffer, valid until the
  /// next forward. Train mode recomputes the effective weight first; eval mode reuses it unless
  /// parameters_changed() was called.
  ConstTensorView forward(ConstTensorView in, Mode mode);

  /// in: this layer's input of the last forward, dy: dL/d output (output_dims(n)). Adds to the
  /// parameter gradients and returns dL/d input (input_dims(n)), valid until the next backward
  /// (an empty view, not computed, when input_gradient is false).
  ConstTensorView backward(ConstTensorView in, ConstTensorView dy, bool input_gradient = true);

  /// Call after writing parameters through their TensorRefs.
  void parameters_changed() noexcept { stale_ = true; }
  /// PyTorch's default: v (or weight) and bias ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)), g = ||v||.
  void initialise(std::mt19937_64& rng);
  /// Appends this layer's tensors, named prefix + suffix, in state_dict order.
  void collect(const std::string& prefix, std::vector<TensorRef>& out);
  /// Effective weight (out, in, kh, kw), PyTorch layout, from the current parameters.
  const std::vector<float>& effective_weight();
  std::size_t parameter_count() const noexcept;

 private:
  static constexpr std::size_t k_chunk_floats = 64 * 1024;  // im2col rows per chunk: 256 KiB

  void prepare();
  /// im2col of examples [i0, i1), columns [j0, j1) only, into col (rows of j1 - j0 floats).
  void im2col(ConstTensorView in, std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1,
              float* col) const noexcept;
  /// dX of examples [i0, i1) from their im2col gradient rows (fan_in wide).
  void col2im(const float* dcol, std::size_t i0, std::size_t i1) noexcept;

  Conv2dConfig cfg_;
  std::size_t in_h_, in_w_, out_h_, out_w_;
  std::size_t fan_in_;         // in * kh * kw
  bool whole_input_;           // kernel == input extent: 1x1 output, the input is the im2col matrix
  WeightNorm wn_;              // g, v when cfg_.weight_norm
  std::vector<float> weight_;  // (out, in, kh, kw): the parameter, or the effective weight under weight norm
  std::vector<float> bias_;    // (out)
  std::vector<float> packed_;  // [u][t][c][o] = weight_[o][c][u][t]: W^T in im2col order, [fan_in][out]
  std::size_t chunk_ = 1;      // examples per im2col chunk
  std::array<std::vector<float>, 2> col_;   // one im2col chunk per thread
  std::array<std::vector<float>, 2> dcol_;  // its gradient rows
  Tensor out_;                 // NHWC (n, oh, ow, out)
  std::vector<float> weight_grad_;  // (out, in, kh, kw) without weight norm
  std::vector<float> bias_grad_;    // (out)
  std::vector<float> gwc_;          // backward scratch: dL/dW [out][fan_in], im2col order
  std::vector<double> gw_;          // the same in PyTorch order
  std::vector<float> wcol_;         // effective weight [out][fan_in] in im2col order (prepare())
  std::vector<std::uint32_t> to_col_;  // PyTorch index (o, c, u, t) -> its place in wcol_
  std::vector<double> bsum_;        // (out) backward scratch: dL/d bias of this batch
  Tensor dx_;                       // NHWC input dims
  bool stale_ = true;          // packed_/weight_ must be recomputed from the parameters
};

}  // namespace myoflow::model
