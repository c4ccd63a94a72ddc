#include "myoflow/model/weight_norm.hpp"

#include <cmath>

namespace myoflow::model {

WeightNorm::WeightNorm(std::size_t out, std::size_t fan_in)
    : out_(out), fan_in_(fan_in), v_(out * fan_in, 0.0f), g_(out, 0.0f), norm_(out, 0.0), g_grad_(out, 0.0f), v_grad_(out * fan_in, 0.0f) {}

void WeightNorm::compute(float* w) noexcept {
  for (std::size_t o = 0; o < out_; ++o) {
    const float* vo = v_.data() + o * fan_in_;
    double ss = 0.0;
    for (std::size_t i = 0; i < fan_in_; ++i) ss += static_cast<double>(vo[i]) * static_cast<double>(vo[i]);
    norm_[o] = std::sqrt(ss);
    const double scale = static_cast<double>(g_[o]) / norm_[o];
    float* wo = w + o * fan_in_;
    for (std::size_t i = 0; i < fan_in_; ++i) wo[i] = static_cast<float>(scale * static_cast<double>(vo[i]));
  }
}

void WeightNorm::backward(const double* gw) noexcept {
  for (std::size_t o = 0; o < out_; ++o) {
    const float* vo = v_.data() + o * fan_in_;
    const double* go = gw + o * fan_in_;
    const double n = norm_[o];
    double dot = 0.0;
    for (std::size_t i = 0; i < fan_in_; ++i) dot += go[i] * static_cast<double>(vo[i]);
    const double dg = dot / n;
    g_grad_[o] += static_cast<float>(dg);
    const double a = static_cast<double>(g_[o]) / n, b = dg / n;
    float* dv = v_grad_.data() + o * fan_in_;
    for (std::size_t i = 0; i < fan_in_; ++i) dv[i] += static_cast<float>(a * (go[i] - b * static_cast<double>(vo[i])));
  }
}

}  // namespace myoflow::model
