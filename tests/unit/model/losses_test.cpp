// Standalone losses on logits (losses.hpp): closed-form values and finite-difference checks of
// the gradients with respect to the logits.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "myoflow/model/losses.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::model;

namespace {
constexpr std::size_t rows = 3, classes = 4;

std::vector<float> sample_logits() {
  return {0.3f, -1.2f, 2.0f, 0.5f, -0.7f, 0.1f, 0.9f, -2.1f, 1.5f, 1.4f, -0.3f, 0.0f};
}

/// Central differences of `loss` at `z` against `analytic`, worst absolute error.
double worst_fd_error(const std::function<double(std::span<const float>)>& loss, std::vector<float> z,
                      const std::vector<float>& analytic) {
  double worst = 0.0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const float z0 = z[i];
    z[i] = z0 + 1e-2f;
    const double up = loss(z);
    const double h_up = static_cast<double>(z[i]) - static_cast<double>(z0);
    z[i] = z0 - 1e-2f;
    const double down = loss(z);
    const double h_down = static_cast<double>(z0) - static_cast<double>(z[i]);
    z[i] = z0;
    const double fd = (up - down) / (h_up + h_down);
    worst = std::max(worst, std::abs(fd - static_cast<double>(analytic[i])));
  }
  return worst;
}
}  // namespace

TEST_SUITE("model.losses") {

TEST_CASE("softmax cross-entropy: value of uniform logits is log K and the gradient matches finite differences") {
  const std::vector<float> zero(rows * classes, 0.0f);
  const std::vector<int> labels{2, 0, 1};
  std::vector<float> grad(rows * classes);
  CHECK(softmax_cross_entropy(zero, classes, labels, grad) == doctest::Approx(std::log(4.0)).epsilon(1e-12));
  CHECK(grad[0] == doctest::Approx(0.25 / 3.0));
  CHECK(grad[2] == doctest::Approx(-0.75 / 3.0));

  const auto z = sample_logits();
  softmax_cross_entropy(z, classes, labels, grad);
  std::vector<float> scratch(rows * classes);
  const auto loss = [&](std::span<const float> x) { return softmax_cross_entropy(x, classes, labels, scratch); };
  CHECK(worst_fd_error(loss, z, grad) < 1e-4);
}

TEST_CASE("softmax cross-entropy: a large logit stays finite") {
  const std::vector<float> z{1000.0f, 0.0f};
  const std::vector<int> labels{1};
  std::vector<float> grad(2);
  CHECK(softmax_cross_entropy(z, 2, labels, grad) == doctest::Approx(1000.0));
  CHECK(grad[0] == doctest::Approx(1.0));
  CHECK(grad[1] == doctest::Approx(-1.0));
}

TEST_CASE("KL divergence: zero for identical distributions and the gradient matches finite differences") {
  const auto z = sample_logits();
  // p = softmax(z), computed here in double.
  std::vector<float> p(rows * classes);
  for (std::size_t r = 0; r < rows; ++r) {
    double s = 0.0;
    for (std::size_t j = 0; j < classes; ++j) s += std::exp(static_cast<double>(z[r * classes + j]));
    for (std::size_t j = 0; j < classes; ++j)
      p[r * classes + j] = static_cast<float>(std::exp(static_cast<double>(z[r * classes + j])) / s);
  }
  std::vector<float> grad(rows * classes);
  CHECK(std::abs(kl_divergence(p, z, classes, grad)) < 1e-6);
  for (const float g : grad) CHECK(std::abs(g) < 1e-6f);

  // A target with a zero (0 log 0 = 0) against other logits.
  const std::vector<float> target{0.1f, 0.2f, 0.7f, 0.0f, 0.25f, 0.25f, 0.25f, 0.25f, 0.0f, 0.0f, 1.0f, 0.0f};
  const double kl = kl_divergence(target, z, classes, grad);
  CHECK(kl > 0.0);
  std::vector<float> scratch(rows * classes);
  const auto loss = [&](std::span<const float> x) { return kl_divergence(target, x, classes, scratch); };
  CHECK(worst_fd_error(loss, z, grad) < 1e-4);

  // Closed form for one row: KL((1, 0) || softmax(0, 0)) = log 2.
  const std::vector<float> one{1.0f, 0.0f}, flat{0.0f, 0.0f};
  std::vector<float> g2(2);
  CHECK(kl_divergence(one, flat, 2, g2) == doctest::Approx(std::log(2.0)).epsilon(1e-12));
}

TEST_CASE("conditional entropy: uniform logits give log K and the gradient matches finite differences") {
  const std::vector<float> zero(rows * classes, 1.5f);
  std::vector<float> grad(rows * classes);
  CHECK(conditional_entropy(zero, classes, grad) == doctest::Approx(std::log(4.0)).epsilon(1e-12));
  for (const float g : grad) CHECK(std::abs(g) < 1e-7f);  // the maximum of the entropy

  const auto z = sample_logits();
  const double h = conditional_entropy(z, classes, grad);
  CHECK(h > 0.0);
  CHECK(h < std::log(4.0));
  std::vector<float> scratch(rows * classes);
  const auto loss = [&](std::span<const float> x) { return conditional_entropy(x, classes, scratch); };
  CHECK(worst_fd_error(loss, z, grad) < 1e-4);
}

TEST_CASE("losses reject bad shapes and labels") {
  const auto z = sample_logits();
  std::vector<float> grad(rows * classes), short_grad(2);
  const std::vector<int> labels{0, 1, 2}, bad_label{0, 4, 1}, two_labels{0, 1};
  CHECK_THROWS_AS(softmax_cross_entropy(z, 5, labels, grad), Error);
  CHECK_THROWS_AS(softmax_cross_entropy(z, 0, labels, grad), Error);
  CHECK_THROWS_AS(softmax_cross_entropy(z, classes, bad_label, grad), Error);
  CHECK_THROWS_AS(softmax_cross_entropy(z, classes, two_labels, grad), Error);
  CHECK_THROWS_AS(conditional_entropy(z, classes, short_grad), Error);
  CHECK_THROWS_AS(kl_divergence(short_grad, z, classes, grad), Error);
  CHECK(conditional_entropy({}, classes, {}) == 0.0);
}

}  // TEST_SUITE
