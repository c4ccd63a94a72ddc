#include "myoflow/eval/statistics.hpp"

#include "myoflow/runtime/error.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace myoflow::eval {

namespace {
/// Ranks of v (1 = smallest), ties averaged; also the tie-correction sum of t^3 - t.
std::vector<double> ranks(const std::vector<double>& v, double* ties = nullptr) {
  std::vector<std::size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  std::sort(idx.begin(), idx.end(), [&](std::size_t x, std::size_t y) { return v[x] < v[y]; });
  std::vector<double> r(v.size());
  double t = 0;
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
    const double avg = (static_cast<double>(i) + static_cast<double>(j)) / 2.0 + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[idx[k]] = avg;
    const auto n = static_cast<double>(j - i + 1);
    t += n * n * n - n;
    i = j + 1;
  }
  if (ties != nullptr) *ties = t;
  return r;
}
// Paired statistics need pairs: vectors of different lengths are a caller's mistake, never cut short.
void same_blocks(std::size_t a, std::size_t b, const char* what) {
  if (a != b) throw Error(Exit::software, "{}: {} and {} blocks; every method must be scored on the same blocks", what, a, b);
}

}  // namespace

std::vector<double> friedman_mean_ranks(const std::vector<std::vector<double>>& scores) {
  const std::size_t k = scores.size(), blocks = k == 0 ? 0 : scores[0].size();
  for (const auto& m : scores) same_blocks(m.size(), blocks, "friedman_mean_ranks");
  std::vector<double> mean(k, 0.0);
  for (std::size_t b = 0; b < blocks; ++b) {
    std::vector<double> neg(k);
    for (std::size_t m = 0; m < k; ++m) neg[m] = -scores[m][b];  // rank 1 = best
    const std::vector<double> r = ranks(neg);
    for (std::size_t m = 0; m < k; ++m) mean[m] += r[m];
  }
  for (auto& x : mean) x = blocks > 0 ? x / static_cast<double>(blocks) : 0.0;
  return mean;
}

double wilcoxon_p(const std::vector<double>& a, const std::vector<double>& b) {
  same_blocks(a.size(), b.size(), "wilcoxon_p");
  std::vector<double> d, mag;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) {
      d.push_back(a[i] - b[i]);
      mag.push_back(std::abs(a[i] - b[i]));
    }
  const auto n = static_cast<double>(d.size());
  if (d.empty()) return 1.0;
  double ties = 0;
  const std::vector<double> r = ranks(mag, &ties);
  double w_plus = 0;
  for (std::size_t i = 0; i < d.size(); ++i)
    if (d[i] > 0) w_plus += r[i];
  const double mu = n * (n + 1) / 4.0;
  const double var = n * (n + 1) * (2 * n + 1) / 24.0 - ties / 48.0;
  if (var <= 0) return 1.0;
  const double z = (w_plus - mu) / std::sqrt(var);
  return std::erfc(std::abs(z) / std::sqrt(2.0));
}

std::vector<double> holm(const std::vector<double>& p) {
  std::vector<std::size_t> idx(p.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  std::sort(idx.begin(), idx.end(), [&](std::size_t x, std::size_t y) { return p[x] < p[y]; });
  std::vector<double> out(p.size());
  double running = 0;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    running = std::max(running, std::min(1.0, static_cast<double>(p.size() - i) * p[idx[i]]));
    out[idx[i]] = running;
  }
  return out;
}

double cohens_dz(const std::vector<double>& a, const std::vector<double>& b) {
  same_blocks(a.size(), b.size(), "cohens_dz");
  const std::size_t n = a.size();
  if (n < 2) return 0.0;
  double s = 0, s2 = 0;
  for (std::size_t i = 0; i < n; ++i) s += a[i] - b[i];
  const double m = s / static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) s2 += (a[i] - b[i] - m) * (a[i] - b[i] - m);
  const double sd = std::sqrt(s2 / static_cast<double>(n - 1));
  return sd > 0 ? m / sd : 0.0;
}

}  // namespace myoflow::eval
