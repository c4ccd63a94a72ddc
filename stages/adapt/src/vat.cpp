#include "myoflow/adapt/vat.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "myoflow/model/losses.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

Vat::Vat(std::size_t max_batch, std::size_t input_size, std::size_t classes, const VatConfig& cfg, std::uint64_t seed)
    : cfg_(cfg), max_batch_(max_batch), in_(input_size), k_(classes), rng_(seed) {
  if (!(cfg.xi > 0) || !(cfg.eps > 0) || cfg.power_iterations < 1)
    throw Error(Exit::usage, "vat: xi {} and eps {} must be > 0 and power_iterations {} >= 1", cfg.xi, cfg.eps,
                cfg.power_iterations);
  d_.resize(max_batch * in_);
  xd_.resize(max_batch * in_);
  g_.resize(max_batch * k_);
  tmp_.resize(max_batch * k_);
}

void Vat::normalise_rows(std::vector<float>& v, std::size_t batch, double scale) const {
  for (std::size_t b = 0; b < batch; ++b) {
    float* row = v.data() + b * in_;
    double n2 = 0;
    for (std::size_t i = 0; i < in_; ++i) n2 += static_cast<double>(row[i]) * static_cast<double>(row[i]);
    const double f = scale / (std::sqrt(n2) + 1e-8);
    for (std::size_t i = 0; i < in_; ++i) row[i] = static_cast<float>(f * static_cast<double>(row[i]));
  }
}

double Vat::backward(model::Network& net, const float* x, std::size_t batch, const float* clean, double weight) {
  if (batch > max_batch_) throw Error(Exit::usage, "vat: batch {} is larger than the {} it was sized for", batch, max_batch_);
  const std::size_t n = batch * in_, nk = batch * k_;
  // Box-Muller: two uniforms in (0, 1] from 53-bit draws give two standard normals.
  const auto uniform = [&] { return (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53; };
  for (std::size_t i = 0; i < n; i += 2) {
    const double r = std::sqrt(-2.0 * std::log(uniform())), t = 2.0 * std::numbers::pi * uniform();
    d_[i] = static_cast<float>(r * std::cos(t));
    if (i + 1 < n) d_[i + 1] = static_cast<float>(r * std::sin(t));
  }
  normalise_rows(d_, batch, cfg_.xi);
  const std::span<const float> target(clean, nk);
  for (int it = 0; it < cfg_.power_iterations; ++it) {
    for (std::size_t i = 0; i < n; ++i) xd_[i] = x[i] + d_[i];
    const model::Outputs& o = net.forward(xd_.data(), batch, model::Mode::train);
    model::kl_divergence(target, {o.gesture_logits.data, nk}, k_, {g_.data(), nk});
    net.input_gradient_only({g_.data(), nk}, {});
    const float* dx = net.input_gradient().data;
    std::copy(dx, dx + n, d_.begin());
    normalise_rows(d_, batch, it + 1 < cfg_.power_iterations ? cfg_.xi : cfg_.eps);
  }
  for (std::size_t i = 0; i < n; ++i) xd_[i] = x[i] + d_[i];
  const model::Outputs& o = net.forward(xd_.data(), batch, model::Mode::train);
  const double loss = model::kl_divergence(target, {o.gesture_logits.data, nk}, k_, {tmp_.data(), nk});
  for (std::size_t i = 0; i < nk; ++i) g_[i] = static_cast<float>(weight * static_cast<double>(tmp_[i]));
  net.backward_logits({g_.data(), nk}, {});
  return loss;
}

}  // namespace myoflow::adapt
