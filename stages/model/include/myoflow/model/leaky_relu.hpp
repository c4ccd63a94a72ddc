#pragma once
// Leaky ReLU, element-wise: y = x for x > 0, slope * x otherwise (slope 0.1 in both networks,
// PyTorch's nn.LeakyReLU(0.1)). Same in train and eval mode. Any NHWC shape (tensor.hpp).
//
// Backward: dX = dY where y > 0, slope * dY elsewhere; for 0 < slope the output has the input's
// sign, so the layer's own output buffer is all backward needs.
// Allocation: only for a batch larger than any reserved or seen before. Not thread-safe.

#include <cstddef>

#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

class LeakyRelu {
 public:
  /// Throws Error(usage) unless 0 <= slope <= 1.
  explicit LeakyRelu(float slope = 0.1f);
  float slope() const noexcept { return slope_; }
  void reserve(std::size_t max_numel) {
    out_.reserve(max_numel);
    dx_.reserve(max_numel);
  }
  ConstTensorView forward(ConstTensorView in, Mode mode);
  /// dy: dL/d output of the last forward. Returns dL/d input, valid until the next backward.
  ConstTensorView backward(ConstTensorView dy);

 private:
  float slope_;
  Tensor out_;  // same dims as the input
  Tensor dx_;   // same dims as the input
};

}  // namespace myoflow::model
