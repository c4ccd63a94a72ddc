#include "myoflow/model/dropout.hpp"

#include <cmath>
#include <cstdint>

#include "myoflow/runtime/error.hpp"
#include "parallel.hpp"

namespace myoflow::model {

Dropout::Dropout(const DropoutConfig& cfg) : cfg_(cfg), rng_(cfg.seed) { set_probability(cfg.p); }

void Dropout::set_probability(float p) {
  if (!(p >= 0.0f && p <= 1.0f)) throw Error(Exit::usage, "dropout: p {} must be in [0, 1]", static_cast<double>(p));
  cfg_.p = p;
}

// y = x * mask, element-wise or one factor per (example, channel); examples shared between threads.
void Dropout::apply_mask(const float* x, float* y, const Dims& dims) const noexcept {
  const std::size_t c = dims.c, spatial = dims.h * dims.w, per_example = spatial * c;
  const float* mask = mask_.data();
  const bool channel_wise = cfg_.channel_wise;
  detail::split_half(dims.n, dims.numel(), [&](std::size_t i0, std::size_t i1) noexcept {
    if (!channel_wise) {
      for (std::size_t i = i0 * per_example; i < i1 * per_example; ++i) y[i] = x[i] * mask[i];
      return;
    }
    for (std::size_t i = i0; i < i1; ++i)
      for (std::size_t s = 0; s < spatial; ++s) {
        const std::size_t base = (i * spatial + s) * c;
        for (std::size_t j = 0; j < c; ++j) y[base + j] = x[base + j] * mask[i * c + j];
      }
  });
}

ConstTensorView Dropout::forward(ConstTensorView in, Mode mode) {
  if (mode == Mode::eval || cfg_.p == 0.0f) {
    mask_.clear();
    return in;
  }
  // Two decisions per 64-bit draw, one per 32-bit half: u * 2^-32 >= p, as an integer comparison
  // (exact: both sides scaled by 2^32). The factor is read from a two-entry table, because the
  // draw is a coin flip and a branch would be mispredicted half the time.
  const auto threshold = static_cast<std::uint64_t>(std::ceil(static_cast<double>(cfg_.p) * 0x1.0p32));
  const float keep = cfg_.p >= 1.0f ? 0.0f : 1.0f / (1.0f - cfg_.p);
  const float factor[2] = {0.0f, keep};
  const std::size_t decisions = cfg_.channel_wise ? in.dims.n * in.dims.c : in.dims.numel();
  mask_.resize(decisions);
  std::size_t d = 0;
  for (; d + 2 <= decisions; d += 2) {
    const std::uint64_t draw = rng_();
    mask_[d] = factor[(draw >> 32) >= threshold];
    mask_[d + 1] = factor[(draw & 0xffffffffu) >= threshold];
  }
  if (d < decisions) mask_[d] = factor[(rng_() >> 32) >= threshold];
  out_.resize(in.dims);
  apply_mask(in.data, out_.data(), in.dims);
  return out_.view();
}

ConstTensorView Dropout::backward(ConstTensorView dy) {
  if (mask_.empty()) return dy;
  dx_.resize(dy.dims);
  apply_mask(dy.data, dx_.data(), dy.dims);
  return dx_.view();
}

}  // namespace myoflow::model
