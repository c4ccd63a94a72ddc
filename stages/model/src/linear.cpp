#include "myoflow/model/linear.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "bias_gradient.hpp"
#include "gemm.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

Linear::Linear(const LinearConfig& cfg) : cfg_(cfg) {
  if (cfg.in_features == 0 || cfg.out_features == 0)
    throw Error(Exit::usage, "linear: zero extent ({} -> {})", cfg.in_features, cfg.out_features);
  if (cfg.weight_norm) wn_ = WeightNorm(cfg.out_features, cfg.in_features);
  weight_.assign(cfg.out_features * cfg.in_features, 0.0f);
  bias_.assign(cfg.bias ? cfg.out_features : 0, 0.0f);
  packed_.assign(cfg.in_features * cfg.out_features, 0.0f);
  weight_grad_.assign(cfg.weight_norm ? 0 : weight_.size(), 0.0f);
  bias_grad_.assign(bias_.size(), 0.0f);
  gw_.assign(weight_.size(), 0.0);
  gwf_.assign(weight_.size(), 0.0f);
  bsum_.assign(bias_.size(), 0.0);
  reserve(1);
}

void Linear::reserve(std::size_t max_rows) {
  out_.reserve(max_rows * cfg_.out_features);
  dyt_.reserve(max_rows * cfg_.out_features);
  dx_.reserve(max_rows * cfg_.in_features);
}

void Linear::prepare() {
  if (cfg_.weight_norm) wn_.compute(weight_.data());
  const std::size_t in = cfg_.in_features, out = cfg_.out_features;
  MatrixMap(packed_.data(), static_cast<Eigen::Index>(in), static_cast<Eigen::Index>(out)) =
      ConstMatrixMap(weight_.data(), static_cast<Eigen::Index>(out), static_cast<Eigen::Index>(in)).transpose();
  stale_ = false;
}

ConstTensorView Linear::forward(ConstTensorView in, Mode mode) {
  assert(in.dims.c == cfg_.in_features);
  if (mode == Mode::train || stale_) prepare();
  out_.resize({in.dims.n, in.dims.h, in.dims.w, cfg_.out_features});
  detail::gemm()(in.dims.rows(), cfg_.out_features, cfg_.in_features, in.data, cfg_.in_features, packed_.data(),
                 cfg_.out_features, cfg_.bias ? bias_.data() : nullptr, out_.data(), cfg_.out_features);
  return out_.view();
}

ConstTensorView Linear::backward(ConstTensorView in, ConstTensorView dy, bool input_gradient) {
  assert(in.dims.c == cfg_.in_features && dy.dims.c == cfg_.out_features && in.dims.rows() == dy.dims.rows());
  const std::size_t rows = in.dims.rows(), nin = cfg_.in_features, nout = cfg_.out_features;
  // dW = dY^T X and dX = dY W on gemm.hpp's kernel; dW widened to double for weight norm.
  dyt_.resize(rows * nout);
  MatrixMap(dyt_.data(), static_cast<Eigen::Index>(nout), static_cast<Eigen::Index>(rows)) =
      ConstMatrixMap(dy.data, static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(nout)).transpose();
  detail::gemm()(nout, nin, rows, dyt_.data(), rows, in.data, nin, nullptr, gwf_.data(), nin);
  for (std::size_t i = 0; i < gw_.size(); ++i) gw_[i] = static_cast<double>(gwf_[i]);
  if (cfg_.weight_norm) {
    wn_.backward(gw_.data());
  } else {
    for (std::size_t i = 0; i < gw_.size(); ++i) weight_grad_[i] += static_cast<float>(gw_[i]);
  }
  if (cfg_.bias) detail::add_bias_gradient(dy.data, rows, nout, bsum_, bias_grad_.data());
  if (!input_gradient) return {};
  dx_.resize(in.dims);
  detail::gemm()(rows, nin, nout, dy.data, nout, weight_.data(), nin, nullptr, dx_.data(), nin);
  return dx_.view();
}

void Linear::initialise(std::mt19937_64& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(cfg_.in_features));
  std::uniform_real_distribution<float> u(-bound, bound);
  float* w = cfg_.weight_norm ? wn_.v() : weight_.data();
  for (std::size_t i = 0; i < weight_.size(); ++i) w[i] = u(rng);
  for (auto& b : bias_) b = u(rng);
  if (cfg_.weight_norm) wn_.set_g_to_norms();
  stale_ = true;
}

void Linear::collect(const std::string& prefix, std::vector<TensorRef>& out) {
  const Shape wshape{cfg_.out_features, cfg_.in_features};
  if (cfg_.weight_norm) {
    if (cfg_.bias)
      out.push_back({prefix + "bias", {cfg_.out_features}, TensorKind::parameter, bias_.data(), nullptr, bias_grad_.data()});
    out.push_back({prefix + "weight_g", {cfg_.out_features, 1}, TensorKind::parameter, wn_.g(), nullptr, wn_.g_grad()});
    out.push_back({prefix + "weight_v", wshape, TensorKind::parameter, wn_.v(), nullptr, wn_.v_grad()});
  } else {
    // nn.Linear registers weight before bias.
    out.push_back({prefix + "weight", wshape, TensorKind::parameter, weight_.data(), nullptr, weight_grad_.data()});
    if (cfg_.bias)
      out.push_back({prefix + "bias", {cfg_.out_features}, TensorKind::parameter, bias_.data(), nullptr, bias_grad_.data()});
  }
}

const std::vector<float>& Linear::effective_weight() {
  if (stale_) prepare();
  return weight_;
}

std::size_t Linear::parameter_count() const noexcept {
  return weight_.size() + bias_.size() + (cfg_.weight_norm ? cfg_.out_features : 0);
}

}  // namespace myoflow::model
