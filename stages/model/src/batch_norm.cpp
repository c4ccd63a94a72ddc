#include "myoflow/model/batch_norm.hpp"

#include <cassert>
#include <cmath>
#include <type_traits>

#include "myoflow/runtime/error.hpp"
#include "parallel.hpp"

namespace myoflow::model {
namespace {

// Per-channel sums over the rows: block(width, j) sums channels [j, j + width) over every row in
// order, with width a compile-time 8 or 1, so that a block's sums stay in registers. The blocks
// are shared between the threads; each channel's sum is the same whoever computes it.
template <class Block>
void split_channels(std::size_t c, std::size_t rows, const Block& block) noexcept {
  const std::size_t blocks = c / 8;
  detail::split(blocks + 1, blocks / 2, rows * c, [&](std::size_t b0, std::size_t b1) noexcept {
    for (std::size_t b = b0; b < b1; ++b) {
      if (b < blocks) {
        block(std::integral_constant<std::size_t, 8>{}, 8 * b);
      } else {
        for (std::size_t j = 8 * blocks; j < c; ++j) block(std::integral_constant<std::size_t, 1>{}, j);
      }
    }
  });
}

}  // namespace

BatchNorm::BatchNorm(const BatchNormConfig& cfg) : cfg_(cfg) {
  if (cfg.channels == 0 || !(cfg.eps > 0.0) || !(cfg.momentum >= 0.0 && cfg.momentum <= 1.0))
    throw Error(Exit::usage, "batch norm: channels {} must be > 0, eps {} > 0, momentum {} in [0, 1]", cfg.channels,
                cfg.eps, cfg.momentum);
  const std::size_t c = cfg.channels;
  gamma_.resize(c);
  beta_.resize(c);
  running_mean_.resize(c);
  running_var_.resize(c);
  scale_.resize(c);
  shift_.resize(c);
  sum_.resize(c);
  sq_.resize(c);
  mean_.resize(c);
  inv_std_.resize(c);
  gamma_grad_.assign(c, 0.0f);
  beta_grad_.assign(c, 0.0f);
  reset();
  reserve(1);
}

void BatchNorm::set_momentum(double momentum) {
  if (!(momentum >= 0.0 && momentum <= 1.0))
    throw Error(Exit::usage, "batch norm: momentum {} is outside [0, 1]", momentum);
  cfg_.momentum = momentum;
}

void BatchNorm::reset() noexcept {
  for (std::size_t j = 0; j < cfg_.channels; ++j) {
    gamma_[j] = 1.0f;
    beta_[j] = 0.0f;
    running_mean_[j] = 0.0f;
    running_var_[j] = 1.0f;
  }
  num_batches_tracked_ = 0;
  stale_ = true;
}

void BatchNorm::reserve(std::size_t max_rows) {
  out_.reserve(max_rows * cfg_.channels);
  x_hat_.reserve(max_rows * cfg_.channels);
  dx_.reserve(max_rows * cfg_.channels);
}

void BatchNorm::prepare_eval() {
  for (std::size_t j = 0; j < cfg_.channels; ++j) {
    const double s = static_cast<double>(gamma_[j]) / std::sqrt(static_cast<double>(running_var_[j]) + cfg_.eps);
    scale_[j] = static_cast<float>(s);
    shift_[j] = static_cast<float>(static_cast<double>(beta_[j]) - static_cast<double>(running_mean_[j]) * s);
  }
  stale_ = false;
}

ConstTensorView BatchNorm::forward(ConstTensorView in, Mode mode) {
  assert(in.dims.c == cfg_.channels);
  const std::size_t rows = in.dims.rows(), c = cfg_.channels;
  out_.resize(in.dims);
  auto x = in.matrix().array();
  auto y = out_.view().matrix().array();
  using RowArray = Eigen::Array<float, 1, Eigen::Dynamic>;
  using ConstRowMap = Eigen::Map<const RowArray>;

  if (mode == Mode::eval) {
    if (stale_) prepare_eval();
    const ConstRowMap scale(scale_.data(), static_cast<Eigen::Index>(c));
    const ConstRowMap shift(shift_.data(), static_cast<Eigen::Index>(c));
    detail::split_half(rows, rows * c, [&](std::size_t r0, std::size_t r1) noexcept {
      const auto r = static_cast<Eigen::Index>(r0), len = static_cast<Eigen::Index>(r1 - r0);
      y.middleRows(r, len) = (x.middleRows(r, len).rowwise() * scale).rowwise() + shift;
    });
    return out_.view();
  }

  if (rows < 2)
    throw Error(Exit::usage, "batch norm: a train-mode forward needs more than 1 value per channel, got {} row(s)",
                rows);
  // Two passes in double: mean, then the mean squared deviation (biased variance). Each channel's
  // sums run over the rows in order; the channels are shared between the threads.
  const double inv_rows = 1.0 / static_cast<double>(rows);
  double* sums = sum_.data();
  double* devs = sq_.data();
  split_channels(c, rows, [&](auto width, std::size_t j) noexcept {
    constexpr std::size_t w = decltype(width)::value;
    double acc[w] = {};
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t q = 0; q < w; ++q) acc[q] += static_cast<double>(in.data[r * c + j + q]);
    double dev[w] = {};
    for (std::size_t q = 0; q < w; ++q) acc[q] *= inv_rows;  // now the mean
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t q = 0; q < w; ++q) {
        const double d = static_cast<double>(in.data[r * c + j + q]) - acc[q];
        dev[q] += d * d;
      }
    for (std::size_t q = 0; q < w; ++q) {
      sums[j + q] = acc[q];
      devs[j + q] = dev[q];
    }
  });
  const double m = cfg_.momentum;
  const double unbias = static_cast<double>(rows) / static_cast<double>(rows - 1);
  for (std::size_t j = 0; j < c; ++j) {
    const double var = sq_[j] * inv_rows;
    mean_[j] = static_cast<float>(sum_[j]);
    inv_std_[j] = static_cast<float>(1.0 / std::sqrt(var + cfg_.eps));
    running_mean_[j] = static_cast<float>((1.0 - m) * static_cast<double>(running_mean_[j]) + m * sum_[j]);
    running_var_[j] = static_cast<float>((1.0 - m) * static_cast<double>(running_var_[j]) + m * var * unbias);
  }
  ++num_batches_tracked_;
  stale_ = true;

  x_hat_.resize({rows, 1, 1, c});
  auto xh = x_hat_.view().matrix().array();
  const ConstRowMap mean(mean_.data(), static_cast<Eigen::Index>(c));
  const ConstRowMap inv_std(inv_std_.data(), static_cast<Eigen::Index>(c));
  const ConstRowMap gamma(gamma_.data(), static_cast<Eigen::Index>(c));
  const ConstRowMap beta(beta_.data(), static_cast<Eigen::Index>(c));
  detail::split_half(rows, rows * c, [&](std::size_t r0, std::size_t r1) noexcept {
    const auto r = static_cast<Eigen::Index>(r0), len = static_cast<Eigen::Index>(r1 - r0);
    xh.middleRows(r, len) = (x.middleRows(r, len).rowwise() - mean).rowwise() * inv_std;
    y.middleRows(r, len) = (xh.middleRows(r, len).rowwise() * gamma).rowwise() + beta;
  });
  return out_.view();
}

ConstTensorView BatchNorm::backward(ConstTensorView dy) {
  const std::size_t rows = dy.dims.rows(), c = cfg_.channels;
  assert(dy.dims.c == c && rows == x_hat_.dims().rows());
  const float* xh = x_hat_.data();
  // sum dY and sum dY * x_hat per channel, over the rows in order; channels shared between threads.
  double* sum = sum_.data();
  double* sq = sq_.data();
  split_channels(c, rows, [&](auto width, std::size_t j) noexcept {
    constexpr std::size_t w = decltype(width)::value;
    double s1[w] = {}, s2[w] = {};
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t q = 0; q < w; ++q) {
        const double d = static_cast<double>(dy.data[r * c + j + q]);
        s1[q] += d;
        s2[q] += d * static_cast<double>(xh[r * c + j + q]);
      }
    for (std::size_t q = 0; q < w; ++q) {
      sum[j + q] = s1[q];
      sq[j + q] = s2[q];
    }
  });
  const double inv_rows = 1.0 / static_cast<double>(rows);
  for (std::size_t j = 0; j < c; ++j) {
    gamma_grad_[j] += static_cast<float>(sq_[j]);
    beta_grad_[j] += static_cast<float>(sum_[j]);
    sum_[j] *= inv_rows;  // now the means of dY and dY * x_hat
    sq_[j] *= inv_rows;
  }
  dx_.resize(dy.dims);
  float* dx = dx_.data();
  detail::split_half(rows, rows * c, [&](std::size_t r0, std::size_t r1) noexcept {
    for (std::size_t r = r0; r < r1; ++r) {
      const float* d = dy.data + r * c;
      const float* h = xh + r * c;
      float* o = dx + r * c;
      for (std::size_t j = 0; j < c; ++j) {
        const double a = static_cast<double>(gamma_[j]) * static_cast<double>(inv_std_[j]);
        o[j] = static_cast<float>(a * (static_cast<double>(d[j]) - sum_[j] - static_cast<double>(h[j]) * sq_[j]));
      }
    }
  });
  return dx_.view();
}

void BatchNorm::collect(const std::string& prefix, std::vector<TensorRef>& out) {
  const Shape s{cfg_.channels};
  out.push_back({prefix + "weight", s, TensorKind::parameter, gamma_.data(), nullptr, gamma_grad_.data()});
  out.push_back({prefix + "bias", s, TensorKind::parameter, beta_.data(), nullptr, beta_grad_.data()});
  out.push_back({prefix + "running_mean", s, TensorKind::buffer, running_mean_.data(), nullptr, nullptr});
  out.push_back({prefix + "running_var", s, TensorKind::buffer, running_var_.data(), nullptr, nullptr});
  out.push_back({prefix + "num_batches_tracked", {}, TensorKind::buffer, nullptr, &num_batches_tracked_, nullptr});
}

}  // namespace myoflow::model
