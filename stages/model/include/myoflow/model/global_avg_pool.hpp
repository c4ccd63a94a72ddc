#pragma once
// Global average pooling (PyTorch's adaptive_avg_pool2d to 1x1, then flatten):
//   y[i][c] = mean over (h, w) of x[i][h][w][c]
// Input NHWC (n, h, w, c) -> output (n, 1, 1, c), i.e. (batch, c). When h = w = 1 (the ConvNet
// on a 10 x 24 spectrogram) it is the identity and the input view is returned as it is.
// Same in train and eval mode. Backward: dX[i][h][w][c] = dY[i][c] / (h*w) (dY itself for 1x1).
// Allocation: only for a batch larger than any reserved or seen before. Not thread-safe.

#include <cstddef>

#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

class GlobalAvgPool {
 public:
  /// max_numel: output values (batch * c); max_in_numel: input values, for backward.
  void reserve(std::size_t max_numel, std::size_t max_in_numel = 0) {
    out_.reserve(max_numel);
    dx_.reserve(max_in_numel);
  }
  ConstTensorView forward(ConstTensorView in, Mode mode);
  /// dy: dL/d output (n, c) of the last forward. Returns dL/d input, valid until the next backward.
  ConstTensorView backward(ConstTensorView dy);

 private:
  Tensor out_;  // (n, 1, 1, c)
  Tensor dx_;   // input dims
  Dims in_dims_;  // of the last forward
};

}  // namespace myoflow::model
