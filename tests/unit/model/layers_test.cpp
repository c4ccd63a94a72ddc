// Each layer against its defining formula, written out as naive loops on small random data.

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "myoflow/model/batch_norm.hpp"
#include "myoflow/model/conv2d.hpp"
#include "myoflow/model/dropout.hpp"
#include "myoflow/model/global_avg_pool.hpp"
#include "myoflow/model/leaky_relu.hpp"
#include "myoflow/model/linear.hpp"
#include "myoflow/model/softmax.hpp"
#include "myoflow/model/weight_norm.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::model;

namespace {

std::vector<float> random_values(std::size_t n, std::uint64_t seed, float lo = -1.0f, float hi = 1.0f) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = u(rng);
  return v;
}

TensorRef find(std::vector<TensorRef>& refs, const std::string& name) {
  for (auto& r : refs)
    if (r.name == name) return r;
  FAIL("no tensor " << name);
  return {};
}

}  // namespace

TEST_SUITE("model.layers") {

TEST_CASE("conv2d is PyTorch's cross-correlation with weight (out, in, kh, kw) on NHWC data") {
  // 2 examples, 3 channels, 5 x 7 input; 4 x (2 x 3) kernels -> (2, 4, 5, 4).
  const std::size_t n = 2, c = 3, h = 5, w = 7, o = 4, kh = 2, kw = 3;
  for (bool wn : {false, true}) {
    Conv2d conv({c, o, kh, kw, wn, true}, h, w);
    std::vector<TensorRef> refs;
    conv.collect("", refs);
    const auto wv = random_values(o * c * kh * kw, 1);
    const auto b = random_values(o, 2);
    const auto g = random_values(o, 3, 0.5f, 2.0f);
    std::copy(wv.begin(), wv.end(), find(refs, wn ? "weight_v" : "weight").f32);
    std::copy(b.begin(), b.end(), find(refs, "bias").f32);
    if (wn) std::copy(g.begin(), g.end(), find(refs, "weight_g").f32);
    conv.parameters_changed();
    const auto x = random_values(n * h * w * c, 4);  // NHWC
    const ConstTensorView y = conv.forward({x.data(), {n, h, w, c}}, Mode::eval);
    REQUIRE(y.dims == Dims{n, h - kh + 1, w - kw + 1, o});

    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t oc = 0; oc < o; ++oc) {
        double norm = 0.0;
        for (std::size_t k = 0; k < c * kh * kw; ++k) norm += std::pow(static_cast<double>(wv[oc * c * kh * kw + k]), 2);
        const double scale = wn ? static_cast<double>(g[oc]) / std::sqrt(norm) : 1.0;
        for (std::size_t yy = 0; yy + kh <= h; ++yy)
          for (std::size_t xx = 0; xx + kw <= w; ++xx) {
            double s = static_cast<double>(b[oc]);
            for (std::size_t ic = 0; ic < c; ++ic)
              for (std::size_t u = 0; u < kh; ++u)
                for (std::size_t t = 0; t < kw; ++t)
                  s += scale * static_cast<double>(wv[((oc * c + ic) * kh + u) * kw + t]) *
                       static_cast<double>(x[((i * h + yy + u) * w + xx + t) * c + ic]);
            const double got = static_cast<double>(y.data[((i * y.dims.h + yy) * y.dims.w + xx) * o + oc]);
            worst = std::max(worst, std::abs(got - s));
          }
      }
    CHECK(worst < 1e-5);
  }
}

TEST_CASE("conv2d with a kernel as large as its input gives a 1x1 output and refuses a larger kernel") {
  Conv2d conv({2, 3, 4, 5, false, false}, 4, 5);
  std::vector<TensorRef> refs;
  conv.collect("", refs);
  REQUIRE(refs.size() == 1);
  const auto wv = random_values(3 * 2 * 4 * 5, 5);
  std::copy(wv.begin(), wv.end(), refs[0].f32);
  conv.parameters_changed();
  const auto x = random_values(4 * 5 * 2, 6);
  const ConstTensorView y = conv.forward({x.data(), {1, 4, 5, 2}}, Mode::eval);
  REQUIRE(y.dims == Dims{1, 1, 1, 3});
  for (std::size_t oc = 0; oc < 3; ++oc) {
    double s = 0.0;
    for (std::size_t ic = 0; ic < 2; ++ic)
      for (std::size_t p = 0; p < 20; ++p)
        s += static_cast<double>(wv[(oc * 2 + ic) * 20 + p]) * static_cast<double>(x[p * 2 + ic]);
    CHECK(static_cast<double>(y.data[oc]) == doctest::Approx(s).epsilon(1e-5));
  }
  CHECK_THROWS_AS(Conv2d({2, 3, 5, 5, false, false}, 4, 5), Error);
}

TEST_CASE("linear is y = x W^T + b with weight (out, in), and weight norm g v / norm(v) per output row") {
  const std::size_t n = 7, in = 19, out = 13;  // odd sizes: every kernel tail
  Linear lin({in, out, true, true});
  std::vector<TensorRef> refs;
  lin.collect("fc.", refs);
  REQUIRE(refs.size() == 3);
  CHECK(refs[1].shape == Shape{out, 1});
  const auto v = random_values(out * in, 7), b = random_values(out, 8), g = random_values(out, 9, 0.5f, 2.0f);
  std::copy(v.begin(), v.end(), find(refs, "fc.weight_v").f32);
  std::copy(b.begin(), b.end(), find(refs, "fc.bias").f32);
  std::copy(g.begin(), g.end(), find(refs, "fc.weight_g").f32);
  lin.parameters_changed();
  const auto x = random_values(n * in, 10);
  const ConstTensorView y = lin.forward({x.data(), {n, 1, 1, in}}, Mode::eval);
  const auto& w = lin.effective_weight();
  for (std::size_t o = 0; o < out; ++o) {
    double norm = 0.0;
    for (std::size_t k = 0; k < in; ++k) norm += std::pow(static_cast<double>(v[o * in + k]), 2);
    double wnorm = 0.0;
    for (std::size_t k = 0; k < in; ++k) wnorm += std::pow(static_cast<double>(w[o * in + k]), 2);
    CHECK(std::sqrt(wnorm) == doctest::Approx(static_cast<double>(g[o])).epsilon(1e-6));
    for (std::size_t i = 0; i < n; ++i) {
      double s = static_cast<double>(b[o]);
      for (std::size_t k = 0; k < in; ++k)
        s += static_cast<double>(g[o]) / std::sqrt(norm) * static_cast<double>(v[o * in + k]) *
             static_cast<double>(x[i * in + k]);
      CHECK(static_cast<double>(y.data[i * out + o]) == doctest::Approx(s).epsilon(1e-5));
    }
  }
}

TEST_CASE("batch norm uses batch statistics in train mode and updates running = 0.01 old + 0.99 batch, unbiased var") {
  const std::size_t rows = 6, c = 3;
  BatchNorm bn({c, 1e-3, 0.99});
  std::vector<TensorRef> refs;
  bn.collect("bn.", refs);
  const std::vector<float> old_mean{0.5f, -1.0f, 2.0f}, old_var{2.0f, 0.5f, 1.0f}, gamma{1.5f, 0.5f, -1.0f},
      beta{0.1f, 0.2f, 0.3f};
  std::copy(old_mean.begin(), old_mean.end(), find(refs, "bn.running_mean").f32);
  std::copy(old_var.begin(), old_var.end(), find(refs, "bn.running_var").f32);
  std::copy(gamma.begin(), gamma.end(), find(refs, "bn.weight").f32);
  std::copy(beta.begin(), beta.end(), find(refs, "bn.bias").f32);
  bn.parameters_changed();
  const auto x = random_values(rows * c, 11, -3.0f, 3.0f);
  const double nr = static_cast<double>(rows);

  const ConstTensorView y = bn.forward({x.data(), {rows, 1, 1, c}}, Mode::train);
  for (std::size_t j = 0; j < c; ++j) {
    double mean = 0.0, ss = 0.0;
    for (std::size_t r = 0; r < rows; ++r) mean += static_cast<double>(x[r * c + j]) / nr;
    for (std::size_t r = 0; r < rows; ++r) ss += std::pow(static_cast<double>(x[r * c + j]) - mean, 2);
    const double biased = ss / nr, unbiased = ss / (nr - 1.0);
    CHECK(static_cast<double>(bn.running_mean()[j]) ==
          doctest::Approx(0.01 * static_cast<double>(old_mean[j]) + 0.99 * mean).epsilon(1e-6));
    CHECK(static_cast<double>(bn.running_var()[j]) ==
          doctest::Approx(0.01 * static_cast<double>(old_var[j]) + 0.99 * unbiased).epsilon(1e-6));
    for (std::size_t r = 0; r < rows; ++r) {
      const double want = (static_cast<double>(x[r * c + j]) - mean) / std::sqrt(biased + 1e-3) *
                              static_cast<double>(gamma[j]) + static_cast<double>(beta[j]);
      CHECK(static_cast<double>(y.data[r * c + j]) == doctest::Approx(want).epsilon(1e-5));
    }
  }
  CHECK(bn.num_batches_tracked() == 1);

  // Eval mode: the running statistics just updated.
  const ConstTensorView ye = bn.forward({x.data(), {rows, 1, 1, c}}, Mode::eval);
  for (std::size_t j = 0; j < c; ++j)
    for (std::size_t r = 0; r < rows; ++r) {
      const double want = (static_cast<double>(x[r * c + j]) - static_cast<double>(bn.running_mean()[j])) /
                              std::sqrt(static_cast<double>(bn.running_var()[j]) + 1e-3) * static_cast<double>(gamma[j]) +
                          static_cast<double>(beta[j]);
      CHECK(static_cast<double>(ye.data[r * c + j]) == doctest::Approx(want).epsilon(1e-5));
    }
  CHECK(bn.num_batches_tracked() == 1);
  CHECK_THROWS_AS(bn.forward({x.data(), {1, 1, 1, c}}, Mode::train), Error);
}

TEST_CASE("batch norm 2-d normalises each channel over examples and positions together") {
  const std::size_t n = 2, h = 2, w = 3, c = 2;
  BatchNorm bn({c});
  const auto x = random_values(n * h * w * c, 12);
  const ConstTensorView y = bn.forward({x.data(), {n, h, w, c}}, Mode::train);
  CHECK(y.dims == Dims{n, h, w, c});
  const double nr = static_cast<double>(n * h * w);
  for (std::size_t j = 0; j < c; ++j) {
    double mean = 0.0, var = 0.0;
    for (std::size_t r = 0; r < n * h * w; ++r) mean += static_cast<double>(y.data[r * c + j]) / nr;
    for (std::size_t r = 0; r < n * h * w; ++r) var += std::pow(static_cast<double>(y.data[r * c + j]) - mean, 2) / nr;
    CHECK(mean == doctest::Approx(0.0).epsilon(1e-6).scale(1.0));
    CHECK(var == doctest::Approx(1.0).epsilon(1e-2));  // eps 1e-3 keeps it just below 1
  }
}

TEST_CASE("channel dropout zeroes whole feature maps and doubles the rest at p 0.5, seeded") {
  const std::size_t n = 8, h = 3, w = 4, c = 16;
  const std::vector<float> x(n * h * w * c, 1.0f);
  Dropout d({0.5f, true, 42});
  const ConstTensorView y = d.forward({x.data(), {n, h, w, c}}, Mode::train);
  std::size_t dropped = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < c; ++j) {
      const float first = y.data[(i * h * w) * c + j];
      CHECK((first == 0.0f || first == 2.0f));
      for (std::size_t p = 1; p < h * w; ++p) CHECK(y.data[(i * h * w + p) * c + j] == first);
      dropped += first == 0.0f ? 1 : 0;
    }
  CHECK(dropped > 32);  // of 128 maps, about 64
  CHECK(dropped < 96);
  Dropout again({0.5f, true, 42});
  const ConstTensorView y2 = again.forward({x.data(), {n, h, w, c}}, Mode::train);
  CHECK(std::equal(y.data, y.data + x.size(), y2.data));
  CHECK(d.forward({x.data(), {n, h, w, c}}, Mode::eval).data == x.data());  // eval: the input itself
}

TEST_CASE("element dropout drops single values, p 0 and eval mode are the identity") {
  const std::vector<float> x(1000, 3.0f);
  Dropout d({0.25f, false, 1});
  const ConstTensorView y = d.forward({x.data(), {10, 1, 1, 100}}, Mode::train);
  std::size_t zeros = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    CHECK((y.data[i] == 0.0f || static_cast<double>(y.data[i]) == doctest::Approx(4.0)));
    zeros += y.data[i] == 0.0f ? 1 : 0;
  }
  CHECK(zeros > 180);
  CHECK(zeros < 320);
  d.set_probability(0.0f);
  CHECK(d.forward({x.data(), {10, 1, 1, 100}}, Mode::train).data == x.data());
  CHECK_THROWS_AS(d.set_probability(1.5f), Error);
}

TEST_CASE("leaky relu keeps positives and scales negatives by 0.1, global pooling averages positions") {
  const std::vector<float> x{-2.0f, -0.5f, 0.0f, 0.5f, 3.0f, -10.0f};
  LeakyRelu act(0.1f);
  const ConstTensorView y = act.forward({x.data(), {1, 1, 1, 6}}, Mode::eval);
  const std::vector<float> want{-0.2f, -0.05f, 0.0f, 0.5f, 3.0f, -1.0f};
  for (std::size_t i = 0; i < 6; ++i) CHECK(static_cast<double>(y.data[i]) == doctest::Approx(static_cast<double>(want[i])));

  GlobalAvgPool pool;
  const std::vector<float> m{1, 10, 2, 20, 3, 30, 4, 40};  // (1, 2, 2, 2) NHWC
  const ConstTensorView p = pool.forward({m.data(), {1, 2, 2, 2}}, Mode::eval);
  CHECK(p.dims == Dims{1, 1, 1, 2});
  CHECK(static_cast<double>(p.data[0]) == doctest::Approx(2.5));
  CHECK(static_cast<double>(p.data[1]) == doctest::Approx(25.0));
}

TEST_CASE("softmax rows sum to 1 and stay finite for logits of 1000") {
  const std::vector<float> z{1000.0f, 999.0f, 0.0f, -1.0f, 0.0f, 1.0f};
  std::vector<float> p(6);
  softmax({z.data(), {2, 1, 1, 3}}, {p.data(), {2, 1, 1, 3}});
  CHECK(static_cast<double>(p[0]) == doctest::Approx(1.0 / (1.0 + std::exp(-1.0))));
  CHECK(p[2] == 0.0f);
  CHECK(static_cast<double>(p[3] + p[4] + p[5]) == doctest::Approx(1.0));
  CHECK(static_cast<double>(p[5]) == doctest::Approx(std::exp(1.0) / (std::exp(-1.0) + 1.0 + std::exp(1.0))));
}

TEST_CASE("weight norm divides each row of v by its norm and scales it by g") {
  WeightNorm wn(2, 3);
  const float v[6] = {3, 0, 4, 1, 1, 1};
  std::copy(v, v + 6, wn.v());
  wn.g()[0] = 10.0f;
  wn.g()[1] = 1.0f;
  float w[6];
  wn.compute(w);
  CHECK(static_cast<double>(w[0]) == doctest::Approx(6.0));
  CHECK(static_cast<double>(w[2]) == doctest::Approx(8.0));
  CHECK(static_cast<double>(w[4]) == doctest::Approx(1.0 / std::sqrt(3.0)));
  CHECK(wn.norms()[0] == doctest::Approx(5.0));
}

}  // TEST_SUITE
