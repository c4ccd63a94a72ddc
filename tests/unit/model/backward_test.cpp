// Backward passes: every layer against central finite differences of a float32 forward (tiny
// shapes, a few random entries), the two networks' backward() likewise, then both networks
// against the PyTorch fixtures (models/<net>/grads/, train/dL_dinput.npy, the loss).
//
// Finite differences: J = sum(r .* y) for a random r (the layer tests), or the network objective
// below, evaluated in double from float32 outputs with step h = 1e-2; |fd - analytic| <=
// 1e-2 * (|analytic| + scale), scale = the largest analytic entry of that tensor (float32
// rounding of J divided by h dominates; measured well inside).

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "myoflow/model/batch_norm.hpp"
#include "myoflow/model/conv2d.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/dropout.hpp"
#include "myoflow/model/global_avg_pool.hpp"
#include "myoflow/model/gradient_reversal.hpp"
#include "myoflow/model/leaky_relu.hpp"
#include "myoflow/model/linear.hpp"
#include "myoflow/model/state_dict.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"
#include "network_fixture.hpp"

long model_test_allocations() noexcept;

using namespace myoflow;
using namespace myoflow::model;
using test::fixture;
using test::model_dir;

namespace {

constexpr float k_h = 1e-2f;
constexpr double k_fd_rtol = 1e-2;
constexpr double k_pre_bn_bias_atol = 1e-6;
constexpr double k_grad_atol = 2e-5;      // times max|g| of the tensor, see the fixture test
constexpr double k_weight_g_atol = 1e-2;
// Networks: a smaller step (fewer LeakyReLU kinks crossed) and an absolute floor of 1e-2 (so
// 1e-4 absolute) for the float32 rounding of J / h, which matters for the pre-BN biases whose
// exact gradient is 0.
constexpr float k_net_h = 2e-3f;
constexpr double k_net_floor = 1e-2;

std::vector<float> random_vector(std::size_t n, std::mt19937_64& rng, float lo = -1.0f, float hi = 1.0f) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = u(rng);
  return v;
}

/// Inputs away from 0 (LeakyReLU's kink): |x| in [0.2, 1].
std::vector<float> random_signed_away_from_zero(std::size_t n, std::mt19937_64& rng) {
  std::vector<float> v = random_vector(n, rng, 0.2f, 1.0f);
  std::bernoulli_distribution s(0.5);
  for (auto& x : v) x = s(rng) ? x : -x;
  return v;
}

double dot(ConstTensorView y, const std::vector<float>& r) {
  double s = 0.0;
  for (std::size_t i = 0; i < y.dims.numel(); ++i) s += static_cast<double>(y.data[i]) * static_cast<double>(r[i]);
  return s;
}

/// Checks the analytic gradient `grad` of J against central differences over `count` random
/// entries of `values` (a float tensor J depends on). J() reruns the forward.
template <class J>
double check_fd(const std::string& what, float* values, const float* grad, std::size_t n, std::size_t count,
                std::mt19937_64& rng, J objective, float h = k_h, double floor = 1e-6) {
  double scale = 0.0;
  for (std::size_t i = 0; i < n; ++i) scale = std::max(scale, std::abs(static_cast<double>(grad[i])));
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(count, n); ++k) {
    const std::size_t i = count >= n ? k : pick(rng);
    const float keep = values[i];
    values[i] = keep + h;
    const double jp = objective();
    values[i] = keep - h;
    const double jm = objective();
    values[i] = keep;
    const double fd = (jp - jm) / (2.0 * static_cast<double>(h));
    const double an = static_cast<double>(grad[i]);
    const double err = std::abs(fd - an) / (std::abs(an) + scale + floor);
    worst = std::max(worst, err);
    CHECK_MESSAGE(err <= k_fd_rtol, what << "[" << i << "]: finite difference " << fd << ", backward " << an);
  }
  return worst;
}

/// Every parameter of a layer (through collect()) and its input, J = sum(r .* forward(x)).
template <class Layer, class Fwd, class Bwd>
void check_layer(const std::string& name, Layer& layer, std::vector<float>& x, Dims in_dims, Fwd fwd, Bwd bwd,
                 std::mt19937_64& rng) {
  const ConstTensorView y0 = fwd(ConstTensorView{x.data(), in_dims});
  const std::vector<float> r = random_vector(y0.dims.numel(), rng);
  std::vector<TensorRef> refs;
  layer.collect("", refs);
  for (auto& t : refs)
    if (t.grad != nullptr) std::fill(t.grad, t.grad + t.numel(), 0.0f);
  const ConstTensorView dx = bwd(ConstTensorView{x.data(), in_dims}, ConstTensorView{r.data(), y0.dims});
  REQUIRE(dx.dims == in_dims);
  const std::vector<float> dxv(dx.data, dx.data + dx.dims.numel());
  const auto objective = [&] {
    layer.parameters_changed();
    return dot(fwd(ConstTensorView{x.data(), in_dims}), r);
  };
  double worst = check_fd(name + " input", x.data(), dxv.data(), x.size(), 8, rng, objective);
  for (auto& t : refs) {
    if (t.kind != TensorKind::parameter) continue;
    REQUIRE(t.grad != nullptr);
    const std::vector<float> g(t.grad, t.grad + t.numel());
    worst = std::max(worst, check_fd(name + " " + t.name, t.f32, g.data(), t.numel(), 6, rng, objective));
  }
  MESSAGE(name << ": max finite-difference error (relative to |g| + max|g|) " << worst);
}

}  // namespace

TEST_SUITE("model.backward") {

TEST_CASE("linear backward, plain and weight-normalised, matches finite differences within 1e-2") {
  std::mt19937_64 rng(11);
  for (const bool wn : {false, true}) {
    Linear fc({5, 3, wn, true});
    fc.initialise(rng);
    std::vector<float> x = random_vector(4 * 5, rng);
    check_layer(wn ? "linear weight-norm" : "linear", fc, x, {4, 1, 1, 5},
                [&](ConstTensorView in) { return fc.forward(in, Mode::train); },
                [&](ConstTensorView in, ConstTensorView dy) { return fc.backward(in, dy); }, rng);
  }
}

TEST_CASE("conv2d backward with col2im and with a whole-input kernel matches finite differences within 1e-2") {
  std::mt19937_64 rng(12);
  struct Case {
    std::size_t kh, kw;
    bool wn;
  };
  for (const Case c : {Case{2, 3, true}, Case{2, 3, false}, Case{4, 5, true}}) {
    Conv2d conv({2, 3, c.kh, c.kw, c.wn, true}, 4, 5);
    conv.initialise(rng);
    std::vector<float> x = random_vector(2 * 4 * 5 * 2, rng);
    check_layer("conv2d " + std::to_string(c.kh) + "x" + std::to_string(c.kw) + (c.wn ? " weight-norm" : ""), conv,
                x, conv.input_dims(2), [&](ConstTensorView in) { return conv.forward(in, Mode::train); },
                [&](ConstTensorView in, ConstTensorView dy) { return conv.backward(in, dy); }, rng);
  }
}

TEST_CASE("conv2d backward over several im2col chunks and both threads' parts matches finite differences within 1e-2") {
  // One example's im2col rows are 10 * 14 * 336 floats, more than a 256 KiB chunk: every example
  // is its own chunk, so dW's chains go on over five chunks and dX is shared between two parts.
  std::mt19937_64 rng(13);
  Conv2d conv({16, 8, 3, 7, true, true}, 12, 20);
  conv.initialise(rng);
  std::vector<float> x = random_vector(5 * 12 * 20 * 16, rng);
  check_layer("conv2d in chunks", conv, x, conv.input_dims(5),
              [&](ConstTensorView in) { return conv.forward(in, Mode::train); },
              [&](ConstTensorView in, ConstTensorView dy) { return conv.backward(in, dy); }, rng);
}

TEST_CASE("batch norm backward in train mode, 1-d and 2-d, matches finite differences within 1e-2") {
  std::mt19937_64 rng(13);
  for (const Dims d : {Dims{6, 1, 1, 3}, Dims{2, 2, 3, 3}}) {
    BatchNorm bn({3, 1e-3, 0.99});
    std::vector<TensorRef> refs;
    bn.collect("", refs);
    for (auto& t : refs)  // non-trivial gamma and beta
      if (t.kind == TensorKind::parameter)
        for (std::size_t i = 0; i < t.numel(); ++i) t.f32[i] = std::uniform_real_distribution<float>(0.5f, 1.5f)(rng);
    std::vector<float> x = random_vector(d.numel(), rng);
    check_layer(d.h == 1 ? "batch norm 1-d" : "batch norm 2-d", bn, x, d,
                [&](ConstTensorView in) { return bn.forward(in, Mode::train); },
                [&](ConstTensorView, ConstTensorView dy) { return bn.backward(dy); }, rng);
  }
}

TEST_CASE("leaky relu 0.1 and global average pooling backward match finite differences within 1e-2") {
  std::mt19937_64 rng(14);
  {
    LeakyRelu act(0.1f);
    std::vector<float> x = random_signed_away_from_zero(3 * 7, rng);
    const Dims d{3, 1, 1, 7};
    const auto y0 = act.forward({x.data(), d}, Mode::train);
    const std::vector<float> r = random_vector(y0.dims.numel(), rng);
    const auto dx = act.backward({r.data(), d});
    const std::vector<float> g(dx.data, dx.data + dx.dims.numel());
    check_fd("leaky relu input", x.data(), g.data(), x.size(), x.size(), rng,
             [&] { return dot(act.forward({x.data(), d}, Mode::train), r); });
  }
  {
    GlobalAvgPool pool;
    const Dims d{2, 2, 3, 4};
    std::vector<float> x = random_vector(d.numel(), rng);
    const auto y0 = pool.forward({x.data(), d}, Mode::train);
    const std::vector<float> r = random_vector(y0.dims.numel(), rng);
    const auto dx = pool.backward({r.data(), y0.dims});
    REQUIRE(dx.dims == d);
    const std::vector<float> g(dx.data, dx.data + dx.dims.numel());
    check_fd("global average pool input", x.data(), g.data(), x.size(), x.size(), rng,
             [&] { return dot(pool.forward({x.data(), d}, Mode::train), r); });
  }
}

TEST_CASE("dropout backward applies the forward's mask, gradient reversal gives -lambda times the gradient") {
  std::mt19937_64 rng(15);
  for (const bool channel_wise : {false, true}) {
    Dropout drop({0.5f, channel_wise, 7});
    const Dims d{3, 2, 2, 4};
    const std::vector<float> x = random_vector(d.numel(), rng);
    drop.forward({x.data(), d}, Mode::train);
    const std::vector<float> r = random_vector(d.numel(), rng);
    const auto dx = drop.backward({r.data(), d});
    const auto& mask = drop.mask();
    std::size_t zeros = 0;
    for (std::size_t i = 0; i < d.n; ++i)
      for (std::size_t s = 0; s < d.h * d.w; ++s)
        for (std::size_t j = 0; j < d.c; ++j) {
          const std::size_t e = (i * d.h * d.w + s) * d.c + j;
          const float m = channel_wise ? mask[i * d.c + j] : mask[e];
          CHECK(dx.data[e] == r[e] * m);
          zeros += m == 0.0f ? 1 : 0;
        }
    CHECK(zeros > 0);
    CHECK(zeros < d.numel());
  }
  Dropout off({0.0f, false, 1});
  const std::vector<float> r = random_vector(8, rng);
  off.forward({r.data(), {2, 1, 1, 4}}, Mode::train);
  CHECK(off.backward({r.data(), {2, 1, 1, 4}}).data == r.data());  // the identity passes dy through

  GradientReversal rev(0.7f);
  std::vector<float> out(r.size());
  rev.backward({r.data(), {2, 1, 1, 4}}, {out.data(), {2, 1, 1, 4}});
  for (std::size_t i = 0; i < r.size(); ++i) CHECK(out[i] == -0.7f * r[i]);
}

TEST_CASE("backward of tiny networks matches finite differences within 1e-2 with the reversal convention") {
  std::mt19937_64 rng(16);
  std::vector<std::unique_ptr<Network>> nets;
  nets.push_back(std::make_unique<TsdDnn>(TsdDnnConfig{3, 6, {5, 4}, 0.0f, 0.1f, 1e-3, 0.99, 1.0f, 3}));
  for (const auto& sizes : {std::vector<std::array<std::size_t, 2>>{{2, 3}, {4, 4}},
                            std::vector<std::array<std::size_t, 2>>{{2, 3}, {2, 2}}}) {
    ConvNetConfig c;
    c.n_classes = 3;
    c.in_channels = 2;
    c.in_height = 5;
    c.in_width = 6;
    c.kernels = {3, 4};
    c.kernel_sizes = sizes;
    c.dropout = 0.0f;
    c.seed = 5;
    // Slope 1: with hundreds of conv pre-activations some lie within a step of LeakyReLU's kink
    // and spoil the differences (LeakyReLU's backward is checked on its own above, and in the
    // real ConvNet against the fixtures).
    c.leaky_slope = 1.0f;
    nets.push_back(std::make_unique<SpectrogramConvNet>(c));
  }
  constexpr double w = 0.3;
  for (auto& net : nets) {
    const std::size_t batch = 6;
    std::vector<float> x = random_vector(batch * net->input_size(), rng);
    std::vector<int> yg(batch), yd(batch);
    for (std::size_t i = 0; i < batch; ++i) {
      yg[i] = static_cast<int>(i % net->n_classes());
      yd[i] = static_cast<int>((i / 2) % 2);
    }
    const auto ce = [](ConstTensorView z, const std::vector<int>& y) {
      double total = 0.0;
      for (std::size_t r = 0; r < z.dims.n; ++r) {
        double mx = -std::numeric_limits<double>::infinity(), s = 0.0;
        for (std::size_t j = 0; j < z.dims.c; ++j) mx = std::max(mx, static_cast<double>(z.data[r * z.dims.c + j]));
        for (std::size_t j = 0; j < z.dims.c; ++j) s += std::exp(static_cast<double>(z.data[r * z.dims.c + j]) - mx);
        total += mx + std::log(s) - static_cast<double>(z.data[r * z.dims.c + static_cast<std::size_t>(y[r])]);
      }
      return total / static_cast<double>(z.dims.n);
    };
    const auto objective = [&](double sign) {
      net->parameters_changed();
      const Outputs& o = net->forward(x.data(), batch, Mode::train);
      return ce(o.gesture_logits, yg) + sign * w * ce(o.domain_logits, yd);
    };
    const double want_loss = objective(1.0);
    net->zero_grad();
    const double loss = net->backward(yg, yd, w);
    CHECK(std::abs(loss - want_loss) <= 1e-6);
    const ConstTensorView dxv = net->input_gradient();
    REQUIRE(dxv.dims.numel() == x.size());
    const std::vector<float> dx(dxv.data, dxv.data + dxv.dims.numel());
    double worst = check_fd(net->architecture() + " input", x.data(), dx.data(), x.size(), 8, rng,
                            [&] { return objective(-1.0); }, k_net_h, k_net_floor);
    for (const auto& key : net->parameter_names()) {
      const std::span<float> g = net->gradient(key);
      const std::vector<float> gv(g.begin(), g.end());
      const double sign = key.starts_with("_output_discriminator") ? 1.0 : -1.0;
      std::span<float> p = net->tensor_data(key);
      worst = std::max(worst, check_fd(net->architecture() + " " + key, p.data(), gv.data(), p.size(), 4, rng,
                                       [&] { return objective(sign); }, k_net_h, k_net_floor));
    }
    MESSAGE(net->architecture() << " (" << net->parameter_count()
                                << " parameters): max finite-difference error " << worst);
  }
}

TEST_CASE("with the input gradient off, backward gives the same parameter gradients and no input gradient") {
  std::vector<std::unique_ptr<Network>> nets;
  // No dropout: each train forward would draw new masks. (Train-mode batch norm uses the batch's
  // statistics, so the running statistics that each forward moves do not enter the gradients.)
  nets.push_back(std::make_unique<TsdDnn>(TsdDnnConfig{.dropout = 0.0f, .seed = 3}));
  nets.push_back(std::make_unique<SpectrogramConvNet>(ConvNetConfig{.dropout = 0.0f, .seed = 3}));
  std::mt19937_64 rng(14);
  for (auto& net : nets) {
    CAPTURE(net->architecture());
    const std::size_t batch = 9;
    const std::vector<float> x = random_vector(batch * net->input_size(), rng);
    std::vector<int> yg(batch), yd(batch);
    for (std::size_t i = 0; i < batch; ++i) {
      yg[i] = static_cast<int>(i % net->n_classes());
      yd[i] = static_cast<int>(i % 2);
    }
    const auto gradients = [&](bool input_gradient) {
      net->set_input_gradient(input_gradient);
      net->zero_grad();
      net->forward(x.data(), batch, Mode::train);
      net->backward(yg, yd, 0.3);
      std::vector<float> all;
      for (const auto& key : net->parameter_names()) {
        const std::span<float> g = net->gradient(key);
        all.insert(all.end(), g.begin(), g.end());
      }
      return all;
    };
    const std::vector<float> with = gradients(true);
    CHECK(net->input_gradient().dims.numel() == x.size());
    CHECK(gradients(false) == with);
    CHECK(net->input_gradient().dims.numel() == 0);
    CHECK_FALSE(net->input_gradient_enabled());
    // input_gradient_only is what VAT calls: it computes the input gradient whatever the switch.
    net->forward(x.data(), batch, Mode::train);
    const std::vector<float> dg(batch * net->n_classes(), 0.1f);
    net->input_gradient_only(dg, {});
    CHECK(net->input_gradient().dims.numel() == x.size());
  }
}

TEST_CASE("backward refuses an eval-mode forward and labels out of range, zero_grad clears") {
  TsdDnn net(TsdDnnConfig{3, 6, {5}, 0.0f, 0.1f, 1e-3, 0.99, 1.0f, 1});
  const std::vector<float> x(4 * 6, 0.5f);
  const std::vector<int> y{0, 1, 2, 0}, bad{0, 1, 3, 0}, d{0, 1, 0, 1};
  net.forward(x.data(), 4, Mode::eval);
  CHECK_THROWS_AS(net.backward(y, d, 0.1), Error);
  net.forward(x.data(), 4, Mode::train);
  CHECK_THROWS_AS(net.backward(bad, d, 0.1), Error);
  CHECK_THROWS_AS(net.backward(y, std::span<const int>(d).first(3), 0.1), Error);
  CHECK_THROWS_AS(net.gradient("_network.0.batch_norm1.running_mean"), Error);
  net.backward(y, {}, 0.0);  // the domain term off: no domain labels needed
  net.zero_grad();
  for (const auto& key : net.parameter_names())
    for (float v : net.gradient(key)) CHECK(v == 0.0f);
}

TEST_CASE("loss within 1e-5, every gradient within 2e-5 max|g| + 1e-4 |g| and dL/dinput of both networks match the fixtures") {
  for (const std::string name : {"convnet", "tsd_dnn"}) {
    std::unique_ptr<Network> net;
    if (name == "convnet")
      net = std::make_unique<SpectrogramConvNet>();
    else
      net = std::make_unique<TsdDnn>();
    import_state_dict(*net, model_dir(name, "init"));
    net->set_dropout(0.0f);
    const std::string dir = "models/" + name + "/";
    const auto x = test::fixture_f32(dir + "train/inputs.npy");
    const auto to_int = [](const std::vector<double>& v) { return std::vector<int>(v.begin(), v.end()); };
    const std::vector<int> yg = to_int(fixture(dir + "train/gesture_labels.npy").values);
    const std::vector<int> yd = to_int(fixture(dir + "train/domain_labels.npy").values);
    const std::size_t batch = yg.size();
    REQUIRE(batch == 32);

    net->forward(x.data(), batch, Mode::train);
    net->zero_grad();
    const double loss = net->backward(yg, yd, 0.1);
    const double want_loss = fixture(dir + "train/loss.npy").values[0];
    MESSAGE(name << " loss " << loss << ", error " << std::abs(loss - want_loss));
    CHECK(std::abs(loss - want_loss) <= 1e-5);

    // The manifest's form, |got - want| <= atol_factor * max|want| + 1e-4 * |want|, reported as
    // the worst ratio of error to that bound. The manifest's atol_factor 1e-6 is not reachable in
    // float32: its own float32 PyTorch run (checks.float32_pytorch_deviation.per_tensor) deviates
    // by up to 1.3e-5 * max|g| (TSD DNN domain head) and, for weight_g (which only BN's eps
    // makes non-zero), by up to 1.0e-2 * max|g| (ConvNet block 1). So: 2e-5 (1e-2 for weight_g).
    // The pre-BN biases (exact gradient 0, stored values are rounding noise) get an absolute
    // tolerance (float32 PyTorch: up to 1.9e-7).
    const auto ratio = [](const float* got, const std::vector<double>& want, double atol_factor) {
      double mx = 0.0, worst = 0.0;
      for (double v : want) mx = std::max(mx, std::abs(v));
      for (std::size_t i = 0; i < want.size(); ++i)
        worst = std::max(worst, std::abs(static_cast<double>(got[i]) - want[i]) /
                                    (atol_factor * mx + 1e-4 * std::abs(want[i])));
      return worst;
    };
    double worst_ratio = 0.0, worst_bias = 0.0;
    for (const auto& key : net->parameter_names()) {
      const auto want = fixture(dir + "grads/" + key + ".npy").values;
      const std::span<float> g = net->gradient(key);
      REQUIRE(g.size() == want.size());
      {
        double mx = 0.0, e = 0.0;
        for (std::size_t i = 0; i < g.size(); ++i) {
          mx = std::max(mx, std::abs(want[i]));
          e = std::max(e, std::abs(static_cast<double>(g[i]) - want[i]));
        }
        MESSAGE(name << " " << key << " max abs error " << e << ", / max|g| " << e / mx);
      }
      if (key.ends_with("conv1.bias") || key.ends_with("fully_connected_1.bias")) {
        double e = 0.0;
        for (std::size_t i = 0; i < g.size(); ++i) e = std::max(e, std::abs(static_cast<double>(g[i]) - want[i]));
        worst_bias = std::max(worst_bias, e);
        CHECK_MESSAGE(e <= k_pre_bn_bias_atol, key << " max abs error " << e);
      } else {
        const double r = ratio(g.data(), want, key.ends_with("weight_g") ? k_weight_g_atol : k_grad_atol);
        worst_ratio = std::max(worst_ratio, r);
        CHECK_MESSAGE(r <= 1.0, key << " error / tolerance " << r);
      }
    }
    const ConstTensorView dx = net->input_gradient();
    const auto want_dx = fixture(dir + "train/dL_dinput.npy").values;
    REQUIRE(dx.dims.numel() == want_dx.size());
    const double r_dx = ratio(dx.data, want_dx, k_grad_atol);
    const double e_dx = test::max_abs_error(dx, want_dx);
    MESSAGE(name << ": parameter gradients worst error / tolerance " << worst_ratio
                 << ", pre-BN bias max abs error " << worst_bias << ", dL/dinput max abs error " << e_dx
                 << " (ratio " << r_dx << ")");
    CHECK(r_dx <= 1.0);

    // The gesture-only input gradient (what VAT needs): domain weight 0.
    net->forward(x.data(), batch, Mode::train);
    net->zero_grad();
    net->backward(yg, {}, 0.0);
    const double r_g = ratio(net->input_gradient().data, fixture(dir + "train/dCEgesture_dinput.npy").values, k_grad_atol);
    MESSAGE(name << ": dCE_gesture/dinput error / tolerance " << r_g);
    CHECK(r_g <= 1.0);

    // No allocation in a second train step of the same batch size.
    const long before = model_test_allocations();
    net->forward(x.data(), batch, Mode::train);
    net->backward(yg, yd, 0.1);
    const long during = model_test_allocations() - before;  // read before CHECK allocates
    CHECK(during == 0);
  }
}

}  // TEST_SUITE
