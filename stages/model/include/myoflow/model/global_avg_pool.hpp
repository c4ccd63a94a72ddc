#pragma once
// Global average pooling (PyTorch's adaptive_avg_pool2d to 1x1, then flatten):
//   y[i][c] = mean over (h, w) of x[i][h][w][c]
// Input NHWC (n, h, w, c) -> output (n, 1, 1, c), i.e. (batch, c). When h = w = 1 (the ConvNet
// on a 10 x 24 spectrogram) it is the identity and the input view is returned as it is.
// Same in train and eval mode. Backward (training issue): dX[i][h][w][c] = dY[i][c] / (h*w).
// Allocation: only for a batch larger than any reserved or seen before. Not thread-safe.

#include <cstddef>

#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

class GlobalAvgPool {
 public:
  void reserve(std::size_t max_numel) { out_.reserve(max_numel); }
  ConstTensorView forward(ConstTensorView in, Mode mode);

 private:
  Tensor out_;  // (n, 1, 1, c)
};

}  // namespace myoflow::model
