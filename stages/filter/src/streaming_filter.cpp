#include "myoflow/filter/streaming_filter.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "myoflow/runtime/error.hpp"

namespace myoflow::filter {

StreamingFilter::StreamingFilter(Sos sos, std::uint32_t n_channels) : sos_(std::move(sos)), n_channels_(n_channels) {
  if (n_channels_ == 0) throw Error(Exit::usage, "streaming filter: needs at least 1 channel (got 0)");
  for (std::size_t s = 0; s < sos_.sections.size(); ++s) {
    const auto& c = sos_.sections[s];
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (!std::isfinite(c[i]))
        throw Error(Exit::usage, "streaming filter: section {} coefficient {} is {}; all must be finite", s, i, c[i]);
    }
    if (c[3] != 1.0)
      throw Error(Exit::usage, "streaming filter: section {} has a0 = {}; each section must be normalised to a0 = 1",
                  s, c[3]);
    coeffs_.insert(coeffs_.end(), {c[0], c[1], c[2], c[4], c[5]});
  }
  state_.assign(std::size_t{n_channels_} * sos_.sections.size() * 2, 0.0);
}

template <class T>
void StreamingFilter::process_impl(const T* in, std::size_t in_stride, T* out, std::size_t out_stride,
                                   std::uint32_t n_channels, std::uint32_t n_samples) noexcept {
  assert(n_channels <= n_channels_ && "StreamingFilter::process: more channels than the filter was built for");
  const std::size_t n_sections = sos_.sections.size();
  const double* coeffs = coeffs_.data();
  const std::uint32_t n_filtered = std::min(n_channels, n_channels_);
  for (std::uint32_t ch = 0; ch < n_filtered; ++ch) {
    const T* x = in + ch * in_stride;
    T* y = out + ch * out_stride;
    double* z = state_.data() + std::size_t{ch} * n_sections * 2;
    for (std::uint32_t n = 0; n < n_samples; ++n) {
      double v = static_cast<double>(x[n]);
      // Transposed direct form II per section, in sosfilt's order of operations.
      for (std::size_t s = 0; s < n_sections; ++s) {
        const double* c = coeffs + 5 * s;  // b0 b1 b2 a1 a2
        double* zs = z + 2 * s;
        const double w = c[0] * v + zs[0];
        zs[0] = c[1] * v - c[3] * w + zs[1];
        zs[1] = c[2] * v - c[4] * w;
        v = w;
      }
      y[n] = static_cast<T>(v);
    }
  }
  for (std::uint32_t ch = n_filtered; ch < n_channels; ++ch) std::fill_n(out + ch * out_stride, n_samples, T{0});
}

void StreamingFilter::process(const float* in, std::size_t in_stride, float* out, std::size_t out_stride,
                              std::uint32_t n_channels, std::uint32_t n_samples) noexcept {
  process_impl(in, in_stride, out, out_stride, n_channels, n_samples);
}

void StreamingFilter::process(const double* in, std::size_t in_stride, double* out, std::size_t out_stride,
                              std::uint32_t n_channels, std::uint32_t n_samples) noexcept {
  process_impl(in, in_stride, out, out_stride, n_channels, n_samples);
}

void StreamingFilter::reset() noexcept { std::fill(state_.begin(), state_.end(), 0.0); }

std::array<double, 2> StreamingFilter::state(std::uint32_t channel, std::size_t section) const noexcept {
  if (channel >= n_channels_ || section >= sos_.sections.size()) return {0.0, 0.0};
  const double* z = state_.data() + (std::size_t{channel} * sos_.sections.size() + section) * 2;
  return {z[0], z[1]};
}

}  // namespace myoflow::filter
