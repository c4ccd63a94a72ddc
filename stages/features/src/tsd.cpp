// The `tsd` feature set: Khushaba's temporal-spatial descriptors (reference section 4.1).
//
//   auto tsd = builtin_registry().create("tsd", {10, 150, 1000.0});   // 385 values

#include "myoflow/features/tsd.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "myoflow/features/registry.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::features {

namespace detail {
void log_power_squared(const double* x, double* out, std::uint32_t n) noexcept;  // tsd_log_power.cpp
}

namespace {

// Khushaba's root-squared moment normalisation: x^0.1 / 0.1.
double root_moment(double x) noexcept { return std::pow(x, 0.1) / 0.1; }

}  // namespace

std::uint64_t Tsd::size_for(std::uint32_t n_channels) noexcept {
  const std::uint64_t c = n_channels;
  return n_descriptors * (c * (c - 1) / 2 + c);
}

Tsd::Tsd(const FeatureConfig& cfg) : n_channels_(cfg.n_channels), n_samples_(cfg.n_samples), size_(0) {
  if (n_channels_ < 1) throw Error(Exit::usage, "tsd: windows of {} channels are not possible", n_channels_);
  if (n_samples_ < 2)
    throw Error(Exit::usage, "tsd: windows of {} samples are too short (N-1 and ddof 1 need 2)", n_samples_);
  const std::uint64_t size = size_for(n_channels_);
  if (size > std::numeric_limits<std::uint32_t>::max())
    throw Error(Exit::usage, "tsd: {} channels give {} values, more than a feature vector can hold", n_channels_,
                size);
  size_ = static_cast<std::uint32_t>(size);
  const std::uint32_t n_pairs = n_channels_ * (n_channels_ - 1) / 2;
  pairs_.reserve(n_pairs);
  for (std::uint32_t i = 0; i < n_channels_; ++i)
    for (std::uint32_t j = i + 1; j < n_channels_; ++j) pairs_.emplace_back(i, j);
  const std::uint32_t n_columns = std::max(n_pairs, n_channels_);
  column_.resize(n_samples_);
  log_power_.resize(n_samples_);
  direct_.resize(n_columns);
  log_.resize(n_columns);
  a_.resize(std::size_t{n_descriptors} * n_columns);
  b_.resize(std::size_t{n_descriptors} * n_columns);
}

std::uint32_t Tsd::between_index(std::uint32_t d, std::uint32_t i, std::uint32_t j) const noexcept {
  const std::uint32_t pair = i * (2 * n_channels_ - i - 1) / 2 + (j - i - 1);
  return d * n_pairs() + pair;
}

std::uint32_t Tsd::within_index(std::uint32_t d, std::uint32_t c) const noexcept {
  return n_descriptors * n_pairs() + d * n_channels_ + c;
}

// Two clones chosen at load time: AVX2 where the CPU has it (the reductions run 4 wide), else SSE2.
__attribute__((target_clones("avx2", "default")))
Tsd::Moments Tsd::moments(const double* v, std::uint32_t n) noexcept {
  // d1 and d2 are the zero-prepended differences of the reference, written per element so the
  // sums can run as SIMD reductions (-fopenmp-simd): each term is computed exactly as before,
  // only the order of the additions differs (a few ulp, far inside the fixtures' 1e-9).
  const auto d1_at = [v](std::uint32_t k) noexcept { return k == 0 ? v[0] : v[k] - v[k - 1]; };
  double sum_v2 = 0.0, sum_d1 = 0.0, sum_d2 = 0.0, tea = 0.0, sum_v = 0.0;
  for (std::uint32_t k = 0; k < std::min<std::uint32_t>(n, 2); ++k) {
    const double d1 = d1_at(k);
    const double d2 = k == 0 ? d1 : d1 - d1_at(0);
    sum_v += v[k];
    sum_v2 += v[k] * v[k];
    sum_d1 += d1 * d1;
    sum_d2 += d2 * d2;
    tea += d1 * d1 - v[k] * d2;
  }
#pragma omp simd reduction(+ : sum_v, sum_v2, sum_d1, sum_d2, tea)
  for (std::uint32_t k = 2; k < n; ++k) {
    const double d1 = v[k] - v[k - 1];
    const double d2 = d1 - (v[k - 1] - v[k - 2]);
    sum_v += v[k];
    sum_v2 += v[k] * v[k];
    sum_d1 += d1 * d1;
    sum_d2 += d2 * d2;
    tea += d1 * d1 - v[k] * d2;
  }
  // COV as numpy's std(ddof=1) / mean: the mean first, then the squared deviations.
  const double mean = sum_v / static_cast<double>(n);
  double sum_dev2 = 0.0;
#pragma omp simd reduction(+ : sum_dev2)
  for (std::uint32_t k = 0; k < n; ++k) sum_dev2 += (v[k] - mean) * (v[k] - mean);
  const double n_minus_1 = static_cast<double>(n - 1);
  return {root_moment(std::sqrt(sum_v2)), root_moment(std::sqrt(sum_d1) / n_minus_1),
          root_moment(std::sqrt(sum_d2) / n_minus_1), std::sqrt(sum_dev2 / n_minus_1) / mean, tea};
}

void Tsd::describe(const Moments* m, std::uint32_t n_columns, double* feat) noexcept {
  // More than two columns: m0, m0-m2 and m0-m4 are divided by the spread of m0 over columns.
  double inv_stdd = 1.0;
  if (n_columns > 2) {
    double sum = 0.0;
    for (std::uint32_t c = 0; c < n_columns; ++c) sum += m[c].m0;
    const double mean = sum / static_cast<double>(n_columns);
    double sum_dev2 = 0.0;
    for (std::uint32_t c = 0; c < n_columns; ++c) sum_dev2 += (m[c].m0 - mean) * (m[c].m0 - mean);
    inv_stdd = 1.0 / std::sqrt(sum_dev2 / static_cast<double>(n_columns - 1));
  }
  const auto ln_abs = [](double x) noexcept { return std::log(std::abs(x)); };
  for (std::uint32_t c = 0; c < n_columns; ++c) {
    const Moments& x = m[c];
    feat[0 * n_columns + c] = ln_abs(x.m0 * inv_stdd);
    feat[1 * n_columns + c] = ln_abs((x.m0 - x.m2) * inv_stdd);
    feat[2 * n_columns + c] = ln_abs((x.m0 - x.m4) * inv_stdd);
    feat[3 * n_columns + c] = ln_abs(x.m0 / (std::abs(x.m0 - x.m2) * std::abs(x.m0 - x.m4)));
    feat[4 * n_columns + c] = ln_abs(x.m2 / std::sqrt(x.m0 * x.m4));
    feat[5 * n_columns + c] = ln_abs(x.cov);
    feat[6 * n_columns + c] = ln_abs(x.tea);
  }
}

std::uint32_t Tsd::compute(const WindowView& w, double* out) noexcept {
  if (w.data == nullptr || w.n_channels != n_channels_ || w.n_samples != n_samples_) {
    for (std::uint32_t i = 0; i < size_; ++i) out[i] = 0.0;
    return size_;
  }
  const std::uint32_t n = n_samples_;
  const auto log_power = [n](const double* v, double* lp) noexcept { detail::log_power_squared(v, lp, n); };
  // f = a b / (|a| + |b|) into out[0 .. 7 * n_columns); anything undefined becomes 0, counted.
  std::uint32_t undefined = 0;
  const auto combine = [&](std::uint32_t n_columns, double* o) noexcept {
    describe(direct_.data(), n_columns, a_.data());
    describe(log_.data(), n_columns, b_.data());
    for (std::uint32_t i = 0; i < n_descriptors * n_columns; ++i) {
      double f = a_[i] * b_[i] / (std::abs(a_[i]) + std::abs(b_[i]));
      if (!std::isfinite(f)) {
        f = 0.0;
        ++undefined;
      }
      o[i] = f;
    }
  };

  // Between channels: the columns of D = V[:, i] - V[:, j].
  const std::uint32_t n_pairs = this->n_pairs();
  for (std::uint32_t p = 0; p < n_pairs; ++p) {
    const double* xi = w.channel(pairs_[p].first);
    const double* xj = w.channel(pairs_[p].second);
    for (std::uint32_t k = 0; k < n; ++k) column_[k] = xi[k] - xj[k];
    log_power(column_.data(), log_power_.data());
    direct_[p] = moments(column_.data(), n);
    log_[p] = moments(log_power_.data(), n);
  }
  combine(n_pairs, out);

  // Within channels: the columns of V.
  for (std::uint32_t c = 0; c < n_channels_; ++c) {
    log_power(w.channel(c), log_power_.data());
    direct_[c] = moments(w.channel(c), n);
    log_[c] = moments(log_power_.data(), n);
  }
  combine(n_channels_, out + std::size_t{n_descriptors} * n_pairs);
  return undefined;
}

// ---- registration --------------------------------------------------------------------------

void register_tsd(Registry& r) {
  r.add({"tsd",
         "Khushaba's temporal-spatial descriptors (SCADANN getTSD): 7 per channel pair, then 7 per channel "
         "(385 for 10 channels)",
         {},
         [](const FeatureConfig& cfg, const runtime::Params&) -> std::unique_ptr<FeatureSet> {
           return std::make_unique<Tsd>(cfg);
         }});
}

}  // namespace myoflow::features
