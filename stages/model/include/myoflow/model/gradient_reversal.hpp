#pragma once
// Gradient reversal (Ganin & Lempitsky 2015), between the feature vector and the domain head:
// forward is the identity (the input view is returned, nothing is copied); backward
// multiplies the incoming gradient by -lambda, so the feature extractor is
// trained to confuse the domain classifier. lambda = 1 in the reference.
// Note for gradient checks: below this layer the back-propagated gradient is that of
// CE_gesture - 0.1 * CE_domain, not of the loss (fixtures' gradient_notes).

#include <cstddef>

#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

class GradientReversal {
 public:
  explicit GradientReversal(float lambda = 1.0f) noexcept : lambda_(lambda) {}
  float lambda() const noexcept { return lambda_; }
  void set_lambda(float lambda) noexcept { lambda_ = lambda; }
  ConstTensorView forward(ConstTensorView in, Mode) const noexcept { return in; }
  /// dx = -lambda * dy; dx must have dy's dims (it may alias dy).
  void backward(ConstTensorView dy, TensorView dx) const noexcept {
    const std::size_t n = dy.dims.numel();
    for (std::size_t i = 0; i < n; ++i) dx.data[i] = -lambda_ * dy.data[i];
  }

 private:
  float lambda_;  // backward: dX = -lambda * dY
};

}  // namespace myoflow::model
