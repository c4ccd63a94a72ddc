// How far the TSD path's rounding takes it from the exact descriptors: the header's formulas
// evaluated again here in long double (64-bit mantissa, 2^11 times finer than double), with
// plain sums in sample order and libm's correctly rounded long double functions. Errors are
// measured against each output's scale, the RMS of that value over the windows, because the
// log of a near-zero descriptor makes a relative error meaningless.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/features/tsd.hpp"

using namespace myoflow;
using namespace myoflow::features;

namespace {

using Exact = long double;

struct Moments {
  Exact m0, m2, m4, cov, tea;
};

Exact root_moment(Exact x) { return std::pow(x, 0.1L) / 0.1L; }

Moments moments(const std::vector<Exact>& v) {
  const auto n = static_cast<Exact>(v.size());
  Exact sum = 0, sum_v2 = 0, sum_d1 = 0, sum_d2 = 0, tea = 0, previous = 0, previous_d1 = 0;
  for (const Exact x : v) {
    const Exact d1 = x - previous, d2 = d1 - previous_d1;
    sum += x;
    sum_v2 += x * x;
    sum_d1 += d1 * d1;
    sum_d2 += d2 * d2;
    tea += d1 * d1 - x * d2;
    previous = x;
    previous_d1 = d1;
  }
  const Exact mean = sum / n;
  Exact dev2 = 0;
  for (const Exact x : v) dev2 += (x - mean) * (x - mean);
  return {root_moment(std::sqrt(sum_v2)), root_moment(std::sqrt(sum_d1) / (n - 1)),
          root_moment(std::sqrt(sum_d2) / (n - 1)), std::sqrt(dev2 / (n - 1)) / mean, tea};
}

// ln|.| of the 7 descriptors, feature-major, as Tsd::describe.
std::vector<Exact> describe(const std::vector<Moments>& m) {
  const std::size_t k = m.size();
  Exact inv_stdd = 1;
  if (k > 2) {
    Exact sum = 0, dev2 = 0;
    for (const auto& x : m) sum += x.m0;
    const Exact mean = sum / static_cast<Exact>(k);
    for (const auto& x : m) dev2 += (x.m0 - mean) * (x.m0 - mean);
    inv_stdd = 1 / std::sqrt(dev2 / static_cast<Exact>(k - 1));
  }
  const auto ln_abs = [](Exact x) { return std::log(std::abs(x)); };
  std::vector<Exact> f(7 * k);
  for (std::size_t c = 0; c < k; ++c) {
    const Moments& x = m[c];
    f[0 * k + c] = ln_abs(x.m0 * inv_stdd);
    f[1 * k + c] = ln_abs((x.m0 - x.m2) * inv_stdd);
    f[2 * k + c] = ln_abs((x.m0 - x.m4) * inv_stdd);
    f[3 * k + c] = ln_abs(x.m0 / (std::abs(x.m0 - x.m2) * std::abs(x.m0 - x.m4)));
    f[4 * k + c] = ln_abs(x.m2 / std::sqrt(x.m0 * x.m4));
    f[5 * k + c] = ln_abs(x.cov);
    f[6 * k + c] = ln_abs(x.tea);
  }
  return f;
}

// f = a b / (|a| + |b|) of the columns and their log-power copies, appended to out.
void represent(const std::vector<std::vector<Exact>>& columns, std::vector<Exact>& out) {
  const Exact eps = 0x1p-52L;  // numpy's spacing(1), as the path uses
  std::vector<Moments> direct, log_power;
  for (const auto& v : columns) {
    direct.push_back(moments(v));
    std::vector<Exact> lp(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) {
      const Exact l = std::log(v[k] * v[k] + eps);
      lp[k] = l * l;
    }
    log_power.push_back(moments(lp));
  }
  const auto a = describe(direct), b = describe(log_power);
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(a[i] * b[i] / (std::abs(a[i]) + std::abs(b[i])));
}

std::vector<Exact> exact_tsd(const double* w, std::uint32_t n_channels, std::uint32_t n) {
  std::vector<Exact> out;
  std::vector<std::vector<Exact>> columns;
  for (std::uint32_t i = 0; i < n_channels; ++i)
    for (std::uint32_t j = i + 1; j < n_channels; ++j) {
      std::vector<Exact> d(n);
      for (std::uint32_t k = 0; k < n; ++k) d[k] = static_cast<Exact>(w[i * n + k]) - static_cast<Exact>(w[j * n + k]);
      columns.push_back(std::move(d));
    }
  represent(columns, out);
  columns.clear();
  for (std::uint32_t i = 0; i < n_channels; ++i) columns.emplace_back(w + i * n, w + (i + 1) * n);
  represent(columns, out);
  return out;
}

// max over windows and outputs of |path - exact| / (RMS of the exact output over the windows).
double worst_scaled_error(const std::vector<double>& windows, std::uint32_t n_windows, std::uint32_t n_channels,
                          std::uint32_t n_samples) {
  Tsd tsd({n_channels, n_samples, 1000.0});
  const std::size_t size = tsd.shape().size(), per_window = std::size_t{n_channels} * n_samples;
  std::vector<double> path(n_windows * size);
  std::vector<Exact> exact;
  for (std::uint32_t w = 0; w < n_windows; ++w) {
    const double* x = windows.data() + w * per_window;
    REQUIRE(tsd.compute({x, n_channels, n_samples, 1000.0}, path.data() + w * size) == 0);
    const auto e = exact_tsd(x, n_channels, n_samples);
    exact.insert(exact.end(), e.begin(), e.end());
  }
  double worst = 0;
  for (std::size_t i = 0; i < size; ++i) {
    Exact ss = 0;
    for (std::uint32_t w = 0; w < n_windows; ++w) ss += exact[w * size + i] * exact[w * size + i];
    const Exact scale = std::sqrt(ss / n_windows);
    for (std::uint32_t w = 0; w < n_windows; ++w)
      worst = std::max(worst, static_cast<double>(std::abs(path[w * size + i] - exact[w * size + i]) / scale));
  }
  return worst;
}

}  // namespace

TEST_SUITE("features.tsd") {

TEST_CASE("every TSD value is within 1e-10 of its scale of the descriptors evaluated in long double") {
  // Measured 1.3e-13 on the fixture windows (COV, a ratio of a spread to a band-passed
  // signal's near-zero mean), every other descriptor within 1.1e-15; float32 output adds at
  // most 2^-24 of the value. The bound leaves room for other recordings. A float32 step in the
  // path (differences, sums or moments) would break it by orders of magnitude: rounding only
  // the input windows to float32 moves COV by up to 5e-3 of its scale (docs/features.md).
  const auto a = test::fixture("filter/windows_filtered.npy");  // [window][channel][sample]
  REQUIRE(a.shape.size() == 3);
  const auto n_windows = static_cast<std::uint32_t>(a.shape[0]), n_channels = static_cast<std::uint32_t>(a.shape[1]),
             n_samples = static_cast<std::uint32_t>(a.shape[2]);
  SUBCASE("the filter's double output") {
    const double worst = worst_scaled_error(a.values, n_windows, n_channels, n_samples);
    MESSAGE("worst |tsd - exact| / scale: ", worst);
    CHECK(worst <= 1e-10);
  }
  SUBCASE("the same windows rounded to float32, as a sample block carries them") {
    std::vector<double> rounded(a.values.begin(), a.values.end());
    for (auto& x : rounded) x = static_cast<float>(x);
    const double worst = worst_scaled_error(rounded, n_windows, n_channels, n_samples);
    MESSAGE("worst |tsd - exact| / scale: ", worst);
    CHECK(worst <= 1e-10);
  }
}

}  // TEST_SUITE
