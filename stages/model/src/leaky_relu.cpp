#include "myoflow/model/leaky_relu.hpp"

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

LeakyRelu::LeakyRelu(float slope) : slope_(slope) {
  if (!(slope >= 0.0f && slope <= 1.0f))
    throw Error(Exit::usage, "leaky relu: slope {} must be in [0, 1]", static_cast<double>(slope));
}

ConstTensorView LeakyRelu::forward(ConstTensorView in, Mode) {
  out_.resize(in.dims);
  const std::size_t n = in.dims.numel();
  const float* x = in.data;
  float* y = out_.data();
  const float s = slope_;
  for (std::size_t i = 0; i < n; ++i) y[i] = x[i] > 0.0f ? x[i] : s * x[i];  // vectorises to a blend
  return out_.view();
}

ConstTensorView LeakyRelu::backward(ConstTensorView dy) {
  dx_.resize(dy.dims);
  const std::size_t n = dy.dims.numel();
  const float* y = out_.data();
  const float* d = dy.data;
  float* dx = dx_.data();
  const float s = slope_;
  for (std::size_t i = 0; i < n; ++i) dx[i] = y[i] > 0.0f ? d[i] : s * d[i];
  return dx_.view();
}

}  // namespace myoflow::model
