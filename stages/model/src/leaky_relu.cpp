#include "myoflow/model/leaky_relu.hpp"

#include "myoflow/runtime/error.hpp"
#include "parallel.hpp"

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
  // Both sides computed, then selected: a branch here is mispredicted half the time, and GCC
  // vectorises only a select (a conditional multiply could trap, so it stays a branch).
  detail::split_half(n, n, [&](std::size_t i0, std::size_t i1) noexcept {
    for (std::size_t i = i0; i < i1; ++i) {
      const float v = x[i], sv = s * v;
      y[i] = v > 0.0f ? v : sv;
    }
  });
  return out_.view();
}

ConstTensorView LeakyRelu::backward(ConstTensorView dy) {
  dx_.resize(dy.dims);
  const std::size_t n = dy.dims.numel();
  const float* y = out_.data();
  const float* d = dy.data;
  float* dx = dx_.data();
  const float s = slope_;
  detail::split_half(n, n, [&](std::size_t i0, std::size_t i1) noexcept {
    for (std::size_t i = i0; i < i1; ++i) {
      const float g = d[i], sg = s * g;
      dx[i] = y[i] > 0.0f ? g : sg;
    }
  });
  return dx_.view();
}

}  // namespace myoflow::model
