#include "myoflow/model/weight_norm.hpp"

#include <cmath>

namespace myoflow::model {
namespace {

// sum of a[i] * b[i] in double: eight interleaved partial sums (lane j takes i = j mod 8), then
// added in a fixed order. A single running sum is one dependent chain that GCC must keep
// scalar; eight chains vectorise, and the order is still the same at every call.
template <class A, class B>
double dot(const A* a, const B* b, std::size_t n) noexcept {
  double part[8] = {};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (std::size_t j = 0; j < 8; ++j) part[j] += static_cast<double>(a[i + j]) * static_cast<double>(b[i + j]);
  for (std::size_t j = 0; i < n; ++i, ++j) part[j] += static_cast<double>(a[i]) * static_cast<double>(b[i]);
  return ((part[0] + part[4]) + (part[1] + part[5])) + ((part[2] + part[6]) + (part[3] + part[7]));
}

}  // namespace

WeightNorm::WeightNorm(std::size_t out, std::size_t fan_in)
    : out_(out), fan_in_(fan_in), v_(out * fan_in, 0.0f), g_(out, 0.0f), norm_(out, 0.0), g_grad_(out, 0.0f), v_grad_(out * fan_in, 0.0f) {}

void WeightNorm::compute(float* w, std::size_t o0, std::size_t o1) noexcept {
  for (std::size_t o = o0; o < o1; ++o) {
    const float* vo = v_.data() + o * fan_in_;
    norm_[o] = std::sqrt(dot(vo, vo, fan_in_));
    const double scale = static_cast<double>(g_[o]) / norm_[o];
    float* wo = w + o * fan_in_;
    for (std::size_t i = 0; i < fan_in_; ++i) wo[i] = static_cast<float>(scale * static_cast<double>(vo[i]));
  }
}

void WeightNorm::set_g_to_norms() noexcept {
  // One chain in index order, as initialisation always summed (the seeded start models' bits).
  for (std::size_t o = 0; o < out_; ++o) {
    const float* vo = v_.data() + o * fan_in_;
    double ss = 0.0;
    for (std::size_t i = 0; i < fan_in_; ++i) ss += static_cast<double>(vo[i]) * static_cast<double>(vo[i]);
    g_[o] = static_cast<float>(std::sqrt(ss));
  }
}

void WeightNorm::backward(const double* gw, std::size_t o0, std::size_t o1) noexcept {
  for (std::size_t o = o0; o < o1; ++o) {
    const float* vo = v_.data() + o * fan_in_;
    const double* go = gw + o * fan_in_;
    const double n = norm_[o];
    const double dg = dot(go, vo, fan_in_) / n;
    g_grad_[o] += static_cast<float>(dg);
    const double a = static_cast<double>(g_[o]) / n, b = dg / n;
    float* dv = v_grad_.data() + o * fan_in_;
    for (std::size_t i = 0; i < fan_in_; ++i) dv[i] += static_cast<float>(a * (go[i] - b * static_cast<double>(vo[i])));
  }
}

}  // namespace myoflow::model
