#include "myoflow/model/conv2d.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "bias_gradient.hpp"
#include "gemm.hpp"
#include "parallel.hpp"
#include "runs.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

Conv2d::Conv2d(const Conv2dConfig& cfg, std::size_t in_h, std::size_t in_w) : cfg_(cfg), in_h_(in_h), in_w_(in_w) {
  if (cfg.in_channels == 0 || cfg.out_channels == 0 || cfg.kernel_h == 0 || cfg.kernel_w == 0 || in_h == 0 ||
      in_w == 0)
    throw Error(Exit::usage, "conv2d: zero extent (in {} x {} x {}, out {}, kernel {} x {})", cfg.in_channels, in_h,
                in_w, cfg.out_channels, cfg.kernel_h, cfg.kernel_w);
  if (cfg.kernel_h > in_h || cfg.kernel_w > in_w)
    throw Error(Exit::usage, "conv2d: kernel {} x {} is larger than the input {} x {} (no padding)", cfg.kernel_h,
                cfg.kernel_w, in_h, in_w);
  out_h_ = in_h - cfg.kernel_h + 1;
  out_w_ = in_w - cfg.kernel_w + 1;
  fan_in_ = cfg.in_channels * cfg.kernel_h * cfg.kernel_w;
  whole_input_ = cfg.kernel_h == in_h && cfg.kernel_w == in_w;
  if (cfg.weight_norm) wn_ = WeightNorm(cfg.out_channels, fan_in_);
  weight_.assign(cfg.out_channels * fan_in_, 0.0f);
  bias_.assign(cfg.bias ? cfg.out_channels : 0, 0.0f);
  packed_.assign(fan_in_ * cfg.out_channels, 0.0f);
  weight_grad_.assign(cfg.weight_norm ? 0 : weight_.size(), 0.0f);
  bias_grad_.assign(bias_.size(), 0.0f);
  gwc_.assign(weight_.size(), 0.0f);
  gw_.assign(weight_.size(), 0.0);
  wcol_.assign(weight_.size(), 0.0f);
  bsum_.assign(bias_.size(), 0.0);
  // to_col_[pt]: where PyTorch's (o, c, u, t) sits in im2col order [o][(u*kw + t)*in + c].
  const std::size_t out = cfg.out_channels, cin = cfg.in_channels, kh = cfg.kernel_h, kw = cfg.kernel_w;
  to_col_.resize(weight_.size());
  for (std::size_t o = 0; o < out; ++o)
    for (std::size_t c = 0; c < cin; ++c)
      for (std::size_t u = 0; u < kh; ++u)
        for (std::size_t t = 0; t < kw; ++t)
          to_col_[((o * cin + c) * kh + u) * kw + t] = static_cast<std::uint32_t>(o * fan_in_ + (u * kw + t) * cin + c);
  // im2col runs a few examples at a time, so that a chunk's rows (and their gradient) stay in L2
  // between being written and being read; at least one example per chunk.
  const std::size_t per_example = out_h_ * out_w_ * fan_in_;
  chunk_ = std::max<std::size_t>(1, k_chunk_floats / per_example);
  if (!whole_input_)
    for (std::size_t p = 0; p < 2; ++p) {
      col_[p].assign(chunk_ * per_example, 0.0f);
      dcol_[p].assign(chunk_ * per_example, 0.0f);
    }
  reserve(1);
}

void Conv2d::reserve(std::size_t max_batch) {
  const std::size_t rows = max_batch * out_h_ * out_w_;
  out_.reserve(rows * cfg_.out_channels);
  dx_.reserve(max_batch * in_h_ * in_w_ * cfg_.in_channels);
}

void Conv2d::prepare() {
  // Every step of a training: output channels are independent, so they are shared between the
  // threads (weight norm per row, the permutation into im2col order within a row, W^T by columns).
  const auto out = static_cast<Eigen::Index>(cfg_.out_channels), fan = static_cast<Eigen::Index>(fan_in_);
  detail::split_half(cfg_.out_channels, 3 * weight_.size(), [&](std::size_t o0, std::size_t o1) noexcept {
    if (cfg_.weight_norm) wn_.compute(weight_.data(), o0, o1);
    for (std::size_t pt = o0 * fan_in_; pt < o1 * fan_in_; ++pt) wcol_[to_col_[pt]] = weight_[pt];
    const auto o = static_cast<Eigen::Index>(o0), len = static_cast<Eigen::Index>(o1 - o0);
    MatrixMap(packed_.data(), fan, out).middleCols(o, len) = ConstMatrixMap(wcol_.data(), out, fan).middleRows(o, len).transpose();
  });
  stale_ = false;
}

void Conv2d::im2col(ConstTensorView in, std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1,
                    float* col) const noexcept {
  const std::size_t cin = cfg_.in_channels, kh = cfg_.kernel_h, run = cfg_.kernel_w * cin, width = j1 - j0;
  for (std::size_t i = i0; i < i1; ++i) {
    const float* xi = in.example(i);  // [in_h][in_w][cin]
    for (std::size_t y = 0; y < out_h_; ++y) {
      float* rows = col + ((i - i0) * out_h_ + y) * out_w_ * width;  // this output row's im2col rows
      for (std::size_t u = 0; u < kh; ++u) {
        // Kernel row u is one contiguous run of the input in NHWC, columns [u*run, (u+1)*run);
        // consecutive output columns start cin floats further on.
        const std::size_t lo = std::max(u * run, j0), hi = std::min((u + 1) * run, j1);
        if (lo < hi)
          detail::copy_runs(rows + (lo - j0), width, xi + (y + u) * in_w_ * cin + (lo - u * run), cin, out_w_, hi - lo);
      }
    }
  }
}

void Conv2d::col2im(const float* dcol, std::size_t i0, std::size_t i1) noexcept {
  const std::size_t cin = cfg_.in_channels, kh = cfg_.kernel_h, run = cfg_.kernel_w * cin;
  const std::size_t per_example = in_h_ * in_w_ * cin;
  std::fill(dx_.data() + i0 * per_example, dx_.data() + i1 * per_example, 0.0f);
  for (std::size_t i = i0; i < i1; ++i) {
    float* dxi = dx_.data() + i * per_example;
    for (std::size_t y = 0; y < out_h_; ++y)
      for (std::size_t x = 0; x < out_w_; ++x) {
        const float* row = dcol + (((i - i0) * out_h_ + y) * out_w_ + x) * fan_in_;
        for (std::size_t u = 0; u < kh; ++u) {
          float* dst = dxi + ((y + u) * in_w_ + x) * cin;
          const float* src = row + u * run;
          for (std::size_t j = 0; j < run; ++j) dst[j] += src[j];
        }
      }
  }
}

ConstTensorView Conv2d::forward(ConstTensorView in, Mode mode) {
  assert(in.dims == input_dims(in.dims.n));
  if (mode == Mode::train || stale_) prepare();
  const std::size_t n = in.dims.n, out = cfg_.out_channels;
  out_.resize(output_dims(n));
  const float* bias = cfg_.bias ? bias_.data() : nullptr;
  if (whole_input_) {  // the input is the im2col matrix
    detail::gemm()(n, out, fan_in_, in.data, fan_in_, packed_.data(), out, bias, out_.data(), out);
    return out_.view();
  }
  // Chunk by chunk: im2col, then its rows' product. Output rows are independent, so the chunks
  // are shared between the threads (each with its own im2col buffer) and no value changes.
  const std::size_t per = out_h_ * out_w_, chunks = (n + chunk_ - 1) / chunk_;
  detail::split_half(chunks, n * per * fan_in_, [&](std::size_t c0, std::size_t c1) noexcept {
    float* col = col_[c0 == 0 ? 0 : 1].data();
    for (std::size_t ch = c0; ch < c1; ++ch) {
      const std::size_t i0 = ch * chunk_, i1 = std::min(n, i0 + chunk_);
      im2col(in, i0, i1, 0, fan_in_, col);
      detail::kernel()((i1 - i0) * per, out, fan_in_, col, fan_in_, packed_.data(), out, bias,
                       out_.data() + i0 * per * out, out);
    }
  });
  return out_.view();
}

ConstTensorView Conv2d::backward(ConstTensorView in, ConstTensorView dy, bool input_gradient) {
  const std::size_t n = in.dims.n;
  assert(in.dims == input_dims(n) && dy.dims == output_dims(n));
  const std::size_t out = cfg_.out_channels;
  const std::size_t rows = n * out_h_ * out_w_;

  // dW = dY^T col in im2col order (float GEMMs that read dY [rows][out] transposed, gemm.hpp's
  // _at_acc on a zeroed dW), then permuted to PyTorch's (out, in, kh, kw). dW's columns are
  // shared between the threads; each element is one chain over all rows in order.
  const std::size_t jsplit = std::min(fan_in_, (fan_in_ / 2 + 15) / 16 * 16);
  const auto zero_dw_columns = [&](std::size_t j0, std::size_t j1) noexcept {
    for (std::size_t o = 0; o < out; ++o) std::fill(gwc_.data() + o * fan_in_ + j0, gwc_.data() + o * fan_in_ + j1, 0.0f);
  };
  if (input_gradient) dx_.resize(in.dims);
  if (whole_input_) {
    detail::split(fan_in_, jsplit, rows * fan_in_, [&](std::size_t j0, std::size_t j1) noexcept {
      zero_dw_columns(j0, j1);
      detail::kernel_at_acc()(out, j1 - j0, rows, dy.data, out, in.data + j0, fan_in_, nullptr, gwc_.data() + j0, fan_in_);
    });
    if (input_gradient)
      detail::gemm()(rows, fan_in_, out, dy.data, out, wcol_.data(), fan_in_, nullptr, dx_.data(), fan_in_);
  } else {
    // Two parts, one per thread (or both in turn on one): part p computes dW's columns
    // [jsplit*p, ...) over every chunk, each chain going on from where the previous chunk left it
    // (gemm.hpp, _at_acc), so each element is the single chain over all rows in order; and dX =
    // col2im(dY W) for its half of the chunks, whose examples are independent.
    const std::size_t per = out_h_ * out_w_, chunks = (n + chunk_ - 1) / chunk_;
    const std::size_t dsplit = input_gradient ? chunks / 2 : 0, dend = input_gradient ? chunks : 0;
    detail::split(2, 1, rows * fan_in_, [&](std::size_t p0, std::size_t p1) noexcept {
      for (std::size_t p = p0; p < p1; ++p) {
        const std::size_t j0 = p == 0 ? 0 : jsplit, j1 = p == 0 ? jsplit : fan_in_;
        const std::size_t d0 = p == 0 ? 0 : dsplit, d1 = p == 0 ? dsplit : dend;
        float* col = col_[p].data();
        float* dcol = dcol_[p].data();
        zero_dw_columns(j0, j1);
        for (std::size_t ch = 0; ch < chunks; ++ch) {
          const std::size_t i0 = ch * chunk_, i1 = std::min(n, i0 + chunk_), r0 = i0 * per, len = (i1 - i0) * per;
          if (j1 > j0) {
            im2col(in, i0, i1, j0, j1, col);
            detail::kernel_at_acc()(out, j1 - j0, len, dy.data + r0 * out, out, col, j1 - j0, nullptr,
                                    gwc_.data() + j0, fan_in_);
          }
          if (ch >= d0 && ch < d1) {
            detail::kernel()(len, fan_in_, out, dy.data + r0 * out, out, wcol_.data(), fan_in_, nullptr, dcol, fan_in_);
            col2im(dcol, i0, i1);
          }
        }
      }
    });
  }
  detail::split_half(out, 3 * gw_.size(), [&](std::size_t o0, std::size_t o1) noexcept {
    for (std::size_t pt = o0 * fan_in_; pt < o1 * fan_in_; ++pt) gw_[pt] = static_cast<double>(gwc_[to_col_[pt]]);
    if (cfg_.weight_norm) {
      wn_.backward(gw_.data(), o0, o1);
    } else {
      for (std::size_t i = o0 * fan_in_; i < o1 * fan_in_; ++i) weight_grad_[i] += static_cast<float>(gw_[i]);
    }
  });
  if (cfg_.bias) detail::add_bias_gradient(dy.data, rows, out, bsum_, bias_grad_.data());
  return input_gradient ? dx_.view() : ConstTensorView{};
}

void Conv2d::initialise(std::mt19937_64& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in_));
  std::uniform_real_distribution<float> u(-bound, bound);
  float* w = cfg_.weight_norm ? wn_.v() : weight_.data();
  for (std::size_t i = 0; i < weight_.size(); ++i) w[i] = u(rng);
  for (auto& b : bias_) b = u(rng);
  if (cfg_.weight_norm) wn_.set_g_to_norms();
  stale_ = true;
}

void Conv2d::collect(const std::string& prefix, std::vector<TensorRef>& out) {
  const Shape wshape{cfg_.out_channels, cfg_.in_channels, cfg_.kernel_h, cfg_.kernel_w};
  if (cfg_.bias)
    out.push_back({prefix + "bias", {cfg_.out_channels}, TensorKind::parameter, bias_.data(), nullptr, bias_grad_.data()});
  if (cfg_.weight_norm) {
    out.push_back(
        {prefix + "weight_g", {cfg_.out_channels, 1, 1, 1}, TensorKind::parameter, wn_.g(), nullptr, wn_.g_grad()});
    out.push_back({prefix + "weight_v", wshape, TensorKind::parameter, wn_.v(), nullptr, wn_.v_grad()});
  } else {
    out.push_back({prefix + "weight", wshape, TensorKind::parameter, weight_.data(), nullptr, weight_grad_.data()});
  }
}

const std::vector<float>& Conv2d::effective_weight() {
  if (stale_) prepare();
  return weight_;
}

std::size_t Conv2d::parameter_count() const noexcept {
  return weight_.size() + bias_.size() + (cfg_.weight_norm ? cfg_.out_channels : 0);
}

}  // namespace myoflow::model
