#include "myoflow/model/adam.hpp"

#include <algorithm>
#include <cmath>

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

namespace {
void check(const AdamConfig& c) {
  if (!(c.lr > 0.0) || !(c.beta1 >= 0.0 && c.beta1 < 1.0) || !(c.beta2 >= 0.0 && c.beta2 < 1.0) || !(c.eps >= 0.0))
    throw Error(Exit::usage, "adam: lr {} must be > 0, betas ({}, {}) in [0, 1), eps {} >= 0", c.lr, c.beta1, c.beta2,
                c.eps);
}
}  // namespace

Adam::Adam(Network& net, const AdamConfig& cfg) : net_(&net), cfg_(cfg) {
  check(cfg);
  for (const auto& key : net.parameter_names()) {
    Slot s;
    s.param = net.tensor_data(key);
    s.grad = net.gradient(key);
    s.m.assign(s.param.size(), 0.0f);
    s.v.assign(s.param.size(), 0.0f);
    slots_.push_back(std::move(s));
  }
}

void Adam::set_lr(double lr) {
  AdamConfig c = cfg_;
  c.lr = lr;
  check(c);
  cfg_ = c;
}

void Adam::step() {
  ++t_;
  // Float32 element arithmetic, as torch.optim.Adam on float32 tensors; the bias corrections in
  // double. The loop vectorises (adam.cpp is built with -fno-math-errno).
  const double t = static_cast<double>(t_);
  const auto b1 = static_cast<float>(cfg_.beta1), b2 = static_cast<float>(cfg_.beta2);
  const auto step_size = static_cast<float>(cfg_.lr / (1.0 - std::pow(cfg_.beta1, t)));
  const auto inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(1.0 - std::pow(cfg_.beta2, t)));
  const auto eps = static_cast<float>(cfg_.eps);
  for (auto& s : slots_) {
    const std::size_t n = s.param.size();
    float* __restrict p = s.param.data();
    float* __restrict m = s.m.data();
    float* __restrict v = s.v.data();
    const float* __restrict g = s.grad.data();
    for (std::size_t i = 0; i < n; ++i) {
      m[i] = b1 * m[i] + (1.0f - b1) * g[i];
      v[i] = b2 * v[i] + (1.0f - b2) * g[i] * g[i];
      p[i] -= step_size * m[i] / (std::sqrt(v[i]) * inv_sqrt_bc2 + eps);
    }
  }
  net_->parameters_changed();
}

AdamState Adam::state() const {
  AdamState s;
  s.lr = cfg_.lr;
  s.step = t_;
  for (const auto& slot : slots_) {
    s.m.insert(s.m.end(), slot.m.begin(), slot.m.end());
    s.v.insert(s.v.end(), slot.v.begin(), slot.v.end());
  }
  return s;
}

void Adam::set_state(const AdamState& s) {
  std::size_t n = 0;
  for (const auto& slot : slots_) n += slot.m.size();
  if (s.m.size() != n || s.v.size() != n || s.step < 0)
    throw Error(Exit::usage, "adam: a state of {} / {} moments (step {}) does not fit this network's {} parameters",
                s.m.size(), s.v.size(), s.step, n);
  set_lr(s.lr);
  t_ = s.step;
  std::size_t at = 0;
  for (auto& slot : slots_) {
    std::copy(s.m.begin() + static_cast<std::ptrdiff_t>(at), s.m.begin() + static_cast<std::ptrdiff_t>(at + slot.m.size()), slot.m.begin());
    std::copy(s.v.begin() + static_cast<std::ptrdiff_t>(at), s.v.begin() + static_cast<std::ptrdiff_t>(at + slot.v.size()), slot.v.begin());
    at += slot.m.size();
  }
}

void Adam::zero_grad() noexcept {
  for (auto& s : slots_) std::fill(s.grad.begin(), s.grad.end(), 0.0f);
}

}  // namespace myoflow::model
