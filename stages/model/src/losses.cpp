#include "myoflow/model/losses.hpp"

#include <algorithm>
#include <cmath>

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

namespace {
/// Checks the shapes and returns the number of rows.
std::size_t check_shape(const char* what, std::size_t size, std::size_t classes, std::size_t grad_size) {
  if (classes == 0 || size % classes != 0)
    throw Error(Exit::usage, "{}: {} logits are not rows x {} classes", what, size, classes);
  if (grad_size != size)
    throw Error(Exit::usage, "{}: gradient has {} elements for {} logits", what, grad_size, size);
  return size / classes;
}

/// Row maximum and log-sum-exp of one row of logits.
struct RowStats {
  double max, lse;  // lse = log sum_k exp(z_k - max)
};

RowStats row_stats(const float* z, std::size_t k) noexcept {
  double mx = static_cast<double>(z[0]);
  for (std::size_t j = 1; j < k; ++j) mx = std::max(mx, static_cast<double>(z[j]));
  double s = 0.0;
  for (std::size_t j = 0; j < k; ++j) s += std::exp(static_cast<double>(z[j]) - mx);
  return {mx, std::log(s)};
}
}  // namespace

double softmax_cross_entropy(std::span<const float> logits, std::size_t classes, std::span<const int> labels,
                             std::span<float> grad) {
  const std::size_t rows = check_shape("softmax_cross_entropy", logits.size(), classes, grad.size());
  if (labels.size() != rows)
    throw Error(Exit::usage, "softmax_cross_entropy: {} labels for {} rows", labels.size(), rows);
  for (std::size_t r = 0; r < rows; ++r)
    if (labels[r] < 0 || static_cast<std::size_t>(labels[r]) >= classes)
      throw Error(Exit::usage, "softmax_cross_entropy: label {} of row {} is outside [0, {})", labels[r], r,
                  classes);
  if (rows == 0) return 0.0;
  const double inv_rows = 1.0 / static_cast<double>(rows);
  double total = 0.0;
  for (std::size_t r = 0; r < rows; ++r) {
    const float* z = logits.data() + r * classes;
    float* d = grad.data() + r * classes;
    const RowStats st = row_stats(z, classes);
    const auto label = static_cast<std::size_t>(labels[r]);
    total += st.max + st.lse - static_cast<double>(z[label]);
    for (std::size_t j = 0; j < classes; ++j) {
      const double q = std::exp(static_cast<double>(z[j]) - st.max - st.lse);
      d[j] = static_cast<float>(inv_rows * (q - (j == label ? 1.0 : 0.0)));
    }
  }
  return total * inv_rows;
}

double kl_divergence(std::span<const float> target, std::span<const float> logits, std::size_t classes,
                     std::span<float> grad) {
  const std::size_t rows = check_shape("kl_divergence", logits.size(), classes, grad.size());
  if (target.size() != logits.size())
    throw Error(Exit::usage, "kl_divergence: target has {} elements for {} logits", target.size(), logits.size());
  if (rows == 0) return 0.0;
  const double inv_rows = 1.0 / static_cast<double>(rows);
  double total = 0.0;
  for (std::size_t r = 0; r < rows; ++r) {
    const float* z = logits.data() + r * classes;
    const float* p = target.data() + r * classes;
    float* d = grad.data() + r * classes;
    const RowStats st = row_stats(z, classes);
    double mass = 0.0;
    for (std::size_t j = 0; j < classes; ++j) {
      const double pj = static_cast<double>(p[j]);
      const double log_q = static_cast<double>(z[j]) - st.max - st.lse;
      mass += pj;
      if (pj != 0.0) total += pj * (std::log(pj) - log_q);
    }
    for (std::size_t j = 0; j < classes; ++j) {
      const double q = std::exp(static_cast<double>(z[j]) - st.max - st.lse);
      d[j] = static_cast<float>(inv_rows * (q * mass - static_cast<double>(p[j])));
    }
  }
  return total * inv_rows;
}

double conditional_entropy(std::span<const float> logits, std::size_t classes, std::span<float> grad) {
  const std::size_t rows = check_shape("conditional_entropy", logits.size(), classes, grad.size());
  if (rows == 0) return 0.0;
  const double inv_rows = 1.0 / static_cast<double>(rows);
  double total = 0.0;
  for (std::size_t r = 0; r < rows; ++r) {
    const float* z = logits.data() + r * classes;
    float* d = grad.data() + r * classes;
    const RowStats st = row_stats(z, classes);
    double h = 0.0;
    for (std::size_t j = 0; j < classes; ++j) {
      const double log_q = static_cast<double>(z[j]) - st.max - st.lse;
      h -= std::exp(log_q) * log_q;
    }
    total += h;
    for (std::size_t j = 0; j < classes; ++j) {
      const double log_q = static_cast<double>(z[j]) - st.max - st.lse;
      d[j] = static_cast<float>(-inv_rows * std::exp(log_q) * (log_q + h));
    }
  }
  return total * inv_rows;
}

}  // namespace myoflow::model
