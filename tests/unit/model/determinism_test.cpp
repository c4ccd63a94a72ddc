// The determinism contract (docs/benchmarks.md, gemm.hpp): a training run gives the same bits
// from run to run and at one or two threads. Every product keeps its summation order whatever
// the row split, the element loops have a fixed order, and dropout draws from its seeded engine.

#include <doctest/doctest.h>

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "myoflow/model/adam.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/threads.hpp"
#include "myoflow/model/tsd_dnn.hpp"

using namespace myoflow;
using namespace myoflow::model;

namespace {

// Every parameter after `steps` Adam steps of DANN-style training (both heads, dropout on) on
// seeded random data; batch 64 makes the ConvNet's products large enough to be split.
std::vector<float> train(const std::string& arch, int n_threads, int steps = 3) {
  const int before = threads();
  set_threads(n_threads);
  std::unique_ptr<Network> net;
  if (arch == "convnet")
    net = std::make_unique<SpectrogramConvNet>(ConvNetConfig{.seed = 7});
  else
    net = std::make_unique<TsdDnn>(TsdDnnConfig{.seed = 7});
  constexpr std::size_t batch = 64;
  const std::size_t n_in = net->input_size();
  std::mt19937_64 rng(11);
  std::normal_distribution<float> value(0.0f, 1.0f);
  std::vector<float> x(batch * n_in);
  std::vector<int> gesture(batch), domain(batch);
  Adam adam(*net, {});
  for (int s = 0; s < steps; ++s) {
    for (auto& v : x) v = value(rng);
    for (std::size_t i = 0; i < batch; ++i) {
      gesture[i] = static_cast<int>(rng() % net->n_classes());
      domain[i] = static_cast<int>(i % 2);
    }
    adam.zero_grad();
    net->forward(x.data(), batch, Mode::train);
    net->backward(gesture, domain, 1.0);
    adam.step();
  }
  std::vector<float> params;
  for (const auto& key : net->parameter_names()) {
    const auto t = net->tensor_data(key);
    params.insert(params.end(), t.begin(), t.end());
  }
  set_threads(before);
  return params;
}

}  // namespace

TEST_SUITE("model.determinism") {

TEST_CASE("three training steps give the same bits twice and at one and two threads, both networks") {
  for (const std::string arch : {"convnet", "tsd-dnn"}) {
    CAPTURE(arch);
    const auto one = train(arch, 1);
    CHECK(train(arch, 1) == one);
    CHECK(train(arch, 2) == one);
  }
}

}  // TEST_SUITE
