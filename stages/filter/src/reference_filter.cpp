#include "myoflow/filter/reference_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "myoflow/runtime/error.hpp"

namespace myoflow::filter {

ReferenceFilter::ReferenceFilter(TransferFunction ba, std::uint32_t n_channels, std::uint32_t n_samples)
    : ba_(std::move(ba)), n_channels_(n_channels), n_samples_(n_samples) {
  if (ba_.b.empty() || ba_.a.empty())
    throw Error(Exit::usage, "reference filter: b has {} and a has {} coefficients; both need at least 1",
                ba_.b.size(), ba_.a.size());
  for (const auto* v : {&ba_.b, &ba_.a}) {
    for (std::size_t i = 0; i < v->size(); ++i) {
      if (!std::isfinite((*v)[i]))
        throw Error(Exit::usage, "reference filter: {}[{}] is {}; all coefficients must be finite",
                    v == &ba_.b ? "b" : "a", i, (*v)[i]);
    }
  }
  if (ba_.a[0] == 0.0) throw Error(Exit::usage, "reference filter: a[0] is 0; the filter is not defined");
  const std::size_t taps = std::max(ba_.b.size(), ba_.a.size());
  if (taps - 1 > max_order)
    throw Error(Exit::usage, "reference filter: order {} exceeds the largest supported order {}", taps - 1, max_order);
  if (n_channels_ == 0 || n_samples_ == 0)
    throw Error(Exit::usage, "reference filter: a window of {} channels x {} samples is empty", n_channels_,
                n_samples_);
  // As lfilter: pad the shorter polynomial with zeros, divide both by a[0].
  ba_.b.resize(taps, 0.0);
  ba_.a.resize(taps, 0.0);
  const double a0 = ba_.a[0];
  for (double& b : ba_.b) b /= a0;
  for (double& a : ba_.a) a /= a0;
}

template <class T> void ReferenceFilter::apply_impl(const T* in, double* out) const noexcept {
  const std::size_t taps = ba_.a.size();
  const double* b = ba_.b.data();
  const double* a = ba_.a.data();
  for (std::uint32_t ch = 0; ch < n_channels_; ++ch) {
    const T* x = in + std::size_t{ch} * n_samples_;
    double* y = out + std::size_t{ch} * n_samples_;
    std::array<double, max_order + 1> z{};  // delays, zero state for every channel of every window
    for (std::uint32_t n = 0; n < n_samples_; ++n) {
      const double xn = static_cast<double>(x[n]);  // read before y[n] is written: in may equal out
      if (taps == 1) {
        y[n] = xn * b[0];
        continue;
      }
      // Transposed direct form II, in lfilter's order of operations.
      const double yn = z[0] + b[0] * xn;
      for (std::size_t k = 1; k + 1 < taps; ++k) z[k - 1] = z[k] + xn * b[k] - yn * a[k];
      z[taps - 2] = xn * b[taps - 1] - yn * a[taps - 1];
      y[n] = yn;
    }
  }
}

void ReferenceFilter::apply(const double* in, double* out) const noexcept { apply_impl(in, out); }
void ReferenceFilter::apply(const float* in, double* out) const noexcept { apply_impl(in, out); }

}  // namespace myoflow::filter
