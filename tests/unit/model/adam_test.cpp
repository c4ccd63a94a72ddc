// Adam against PyTorch (models/<net>/adam_step/: every parameter after one step of a fresh
// optimiser, lr 0.001316, betas (0.5, 0.999), eps 1e-8, from the fixture's gradients), and the
// bias-corrected rule over several steps on hand-set gradients.
//
// Fixture tolerance (manifest gradient_notes, float32 port): elements whose fixture gradient is
// >= 1e-5 in magnitude within atol 1e-6; the others (rounding-noise gradients such as the pre-BN
// biases, where the move lr * g / (|g| + eps) is ill-conditioned) within 2 * lr.

#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "myoflow/model/adam.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/state_dict.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"
#include "network_fixture.hpp"

long model_test_allocations() noexcept;

using namespace myoflow;
using namespace myoflow::model;
using test::fixture;
using test::model_dir;

TEST_SUITE("model.adam") {

TEST_CASE("one Adam step from the backward gradients matches adam_step of both networks") {
  constexpr double lr = 0.001316;  // manifests, adam_step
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
    const auto yg_d = fixture(dir + "train/gesture_labels.npy").values;
    const auto yd_d = fixture(dir + "train/domain_labels.npy").values;
    const std::vector<int> yg(yg_d.begin(), yg_d.end()), yd(yd_d.begin(), yd_d.end());

    Adam adam(*net, {lr, 0.5, 0.999, 1e-8});
    net->forward(x.data(), yg.size(), Mode::train);
    adam.zero_grad();
    net->backward(yg, yd, 0.1);
    const long before = model_test_allocations();
    adam.step();
    const long during = model_test_allocations() - before;
    CHECK(during == 0);
    CHECK(adam.steps() == 1);

    double worst_big = 0.0, worst_small = 0.0;
    for (const auto& key : net->parameter_names()) {
      const auto want = fixture(dir + "adam_step/" + key + ".npy").values;
      const auto g = fixture(dir + "grads/" + key + ".npy").values;
      const auto got = net->get(key);
      REQUIRE(got.size() == want.size());
      for (std::size_t i = 0; i < got.size(); ++i) {
        const double e = std::abs(got[i] - want[i]);
        if (std::abs(g[i]) >= 1e-5)
          worst_big = std::max(worst_big, e);
        else
          worst_small = std::max(worst_small, e);
      }
    }
    MESSAGE(name << " Adam step max abs error: |grad| >= 1e-5 " << worst_big << ", |grad| < 1e-5 " << worst_small);
    CHECK(worst_big <= 1e-6);
    CHECK(worst_small <= 2.0 * lr);
  }
}

TEST_CASE("Adam applies the bias-corrected PyTorch rule over several steps and refuses bad settings") {
  TsdDnn net(TsdDnnConfig{3, 4, {2}, 0.0f, 0.1f, 1e-3, 0.99, 1.0f, 9});
  const AdamConfig cfg{0.01, 0.5, 0.999, 1e-8};
  Adam adam(net, cfg);
  const std::string key = "_output.weight";
  const std::vector<double> p0 = net.get(key);
  const double grads[3] = {0.3, -0.05, 2e-9};
  double m = 0.0, v = 0.0, p = p0[0];
  for (int t = 1; t <= 3; ++t) {
    for (float& gi : net.gradient(key)) gi = static_cast<float>(grads[t - 1]);
    adam.step();
    const double g = static_cast<double>(static_cast<float>(grads[t - 1]));
    m = 0.5 * m + 0.5 * g;
    v = 0.999 * v + 0.001 * g * g;
    p -= cfg.lr / (1.0 - std::pow(0.5, t)) * m / (std::sqrt(v) / std::sqrt(1.0 - std::pow(0.999, t)) + cfg.eps);
    CHECK(std::abs(net.get(key)[0] - p) <= 1e-6 * std::abs(p) + 1e-7);
  }
  CHECK(adam.steps() == 3);
  adam.zero_grad();
  for (float gi : net.gradient(key)) CHECK(gi == 0.0f);
  CHECK_THROWS_AS(adam.set_lr(0.0), Error);
  CHECK_THROWS_AS(Adam(net, {0.01, 1.0, 0.999, 1e-8}), Error);
}

}  // TEST_SUITE
