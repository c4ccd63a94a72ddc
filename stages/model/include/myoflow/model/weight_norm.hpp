#pragma once
// Weight normalisation (Salimans & Kingma 2016; torch.nn.utils.weight_norm, dim 0):
//
//   w[o][...] = g[o] * v[o][...] / ||v[o]||,   ||v[o]|| = sqrt(sum over all dims but 0 of v^2)
//
// per output unit o. Learnable: v (the layer's weight shape), g (out, 1, ...). The effective
// weight w is recomputed from them (PyTorch does it on every forward; here on every train-mode
// forward and whenever the parameters changed). The norm and <gw, v> are accumulated in double,
// in eight interleaved partial sums added in a fixed order.
//
// Layout: v and w [out][fan_in] row-major, fan_in = the product of all dims but 0 in PyTorch
// order (conv: in*kh*kw, index (ic*kh + y)*kw + x); g [out].
//
// Backward: with gw = dL/dw and n = ||v[o]||, dL/dg = <gw, v> / n and
// dL/dv = (g / n) * (gw - (dL/dg / n) * v), with n from the last compute(); backward() adds
// them to g_grad() and v_grad() (same layouts as g and v), in double.

#include <cstddef>
#include <vector>

namespace myoflow::model {

class WeightNorm {
 public:
  WeightNorm() = default;
  /// v of `out` rows by `fan_in` values; v and g start at zero (set them by name).
  WeightNorm(std::size_t out, std::size_t fan_in);

  std::size_t out() const noexcept { return out_; }
  std::size_t fan_in() const noexcept { return fan_in_; }
  float* v() noexcept { return v_.data(); }  // [out][fan_in]
  float* g() noexcept { return g_.data(); }  // [out]
  const float* v() const noexcept { return v_.data(); }
  const float* g() const noexcept { return g_.data(); }
  float* g_grad() noexcept { return g_grad_.data(); }  // [out]
  float* v_grad() noexcept { return v_grad_.data(); }  // [out][fan_in]
  /// ||v[o]|| from the last compute(), [out].
  const std::vector<double>& norms() const noexcept { return norm_; }

  /// g[o] = ||v[o]||, so that w = v (PyTorch's weight_norm at registration; the layers' initialise()).
  void set_g_to_norms() noexcept;
  /// Writes the effective weight w [out][fan_in]. A zero row of v gives a non-finite row (as PyTorch).
  void compute(float* w) noexcept { compute(w, 0, out_); }
  /// Adds dL/dg and dL/dv for gw = dL/dw [out][fan_in] (the weight of the last compute()).
  void backward(const double* gw) noexcept { backward(gw, 0, out_); }
  /// The same for rows [o0, o1) only: rows are independent, so two threads may take a part each.
  void compute(float* w, std::size_t o0, std::size_t o1) noexcept;
  void backward(const double* gw, std::size_t o0, std::size_t o1) noexcept;

 private:
  std::size_t out_ = 0, fan_in_ = 0;
  std::vector<float> v_;      // [out][fan_in]
  std::vector<float> g_;      // [out]
  std::vector<double> norm_;  // [out], from the last compute()
  std::vector<float> g_grad_, v_grad_;  // like g_ and v_
};

}  // namespace myoflow::model
