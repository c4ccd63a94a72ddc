// Behaviour of the networks beyond conformance: the import refuses bad folders (all or
// nothing), named access checks shapes, forwards are deterministic, a batch equals single
// examples bit for bit, and the batch-1 eval path does not allocate.

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "myoflow/model/convnet.hpp"
#include "myoflow/model/state_dict.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"
#include "network_fixture.hpp"

// Every operator new in this binary is counted (allocation_counter_test.cpp).
long model_test_allocations() noexcept;

using namespace myoflow;
using namespace myoflow::model;
using test::model_dir;
namespace fs = std::filesystem;

namespace {

std::unique_ptr<Network> make(const std::string& name) {
  if (name == "convnet") return std::make_unique<SpectrogramConvNet>();
  return std::make_unique<TsdDnn>();
}

/// A private copy of a fixture folder under /tmp, removed at the end of the test.
struct TempCopy {
  fs::path dir;
  explicit TempCopy(const std::string& from) {
    static int counter = 0;
    dir = fs::temp_directory_path() / ("myoflow-model-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::create_directories(dir);
    for (const auto& e : fs::directory_iterator(from)) fs::copy_file(e.path(), dir / e.path().filename());
  }
  ~TempCopy() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string str() const { return dir.string(); }
};

std::string import_error(Network& n, const std::string& folder, StateSubset subset = StateSubset::all) {
  try {
    import_state_dict(n, folder, subset);
  } catch (const Error& e) {
    return e.what();
  }
  return {};
}

std::vector<float> random_inputs(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 2.0f);
  std::vector<float> x(n);
  for (auto& v : x) v = u(rng);
  return x;
}

}  // namespace

TEST_SUITE("model.networks") {

TEST_CASE("an import refuses a missing key, an extra key and a wrong shape, names them and loads nothing") {
  SpectrogramConvNet n;
  import_state_dict(n, model_dir("convnet", "init"));
  const auto before = n.get("_network_TCN.1.conv1.weight_v");

  SUBCASE("missing") {
    TempCopy t(model_dir("convnet", "init"));
    fs::remove(t.dir / "_network_TCN.2.batch_norm1.running_var.npy");
    const std::string e = import_error(n, t.str());
    CHECK(e.find("missing 1 tensor(s): _network_TCN.2.batch_norm1.running_var") != std::string::npos);
  }
  SUBCASE("extra") {
    TempCopy t(model_dir("convnet", "init"));
    const float v[3] = {1, 2, 3};
    runtime::write_npy((t.dir / "_network_TCN.4.conv1.bias.npy").string(), {3}, v);
    const std::string e = import_error(n, t.str());
    CHECK(e.find("'_network_TCN.4.conv1.bias' is not a tensor of this network") != std::string::npos);
  }
  SUBCASE("wrong shape, with both shapes in the message") {
    TempCopy t(model_dir("convnet", "init"));
    std::vector<float> v(32 * 16 * 3 * 6, 0.5f);
    runtime::write_npy((t.dir / "_network_TCN.1.conv1.weight_v.npy").string(), {32, 16, 3, 6}, v.data());
    const std::string e = import_error(n, t.str());
    CHECK(e.find("'_network_TCN.1.conv1.weight_v' has shape (32, 16, 3, 7) in the network, (32, 16, 3, 6) was given") !=
          std::string::npos);
  }
  SUBCASE("a non-finite value") {
    TempCopy t(model_dir("convnet", "init"));
    std::vector<float> v(16, 0.1f);
    v[5] = NAN;
    runtime::write_npy((t.dir / "_network_TCN.0.conv1.bias.npy").string(), {16}, v.data());
    const std::string e = import_error(n, t.str());
    CHECK(e.find("'_network_TCN.0.conv1.bias' holds a non-finite value") != std::string::npos);
  }
  SUBCASE("another network's folder") {
    const std::string e = import_error(n, model_dir("tsd_dnn", "init"));
    CHECK(e.find("missing 34 tensor(s): _network_TCN.0.batch_norm1.bias") != std::string::npos);  // the heads' biases fit
    CHECK(e.find("'_output.weight' has shape (11, 128) in the network, (11, 200) was given") != std::string::npos);
    CHECK(e.find("'_network.0.fully_connected_1.weight_v' is not a tensor of this network") != std::string::npos);
  }
  SUBCASE("buffers where parameters are expected") {
    const std::string e = import_error(n, model_dir("convnet", "init"), StateSubset::parameters);
    CHECK(e.find("'_network_TCN.0.batch_norm1.running_mean' is a buffer and does not belong") != std::string::npos);
  }
  CHECK(n.get("_network_TCN.1.conv1.weight_v") == before);  // nothing was loaded
}

TEST_CASE("the .net.N. aliases of the reference state_dict name the same tensors") {
  TsdDnn n;
  import_state_dict(n, model_dir("tsd_dnn", "init"));
  CHECK(n.canonical_name("_network.1.net.0.weight_v") == "_network.1.fully_connected_1.weight_v");
  CHECK(n.get("_network.2.net.1.running_var") == n.get("_network.2.batch_norm1.running_var"));
  // An alias folder imports, and an alias file beside its attribute file must agree.
  TempCopy t(model_dir("tsd_dnn", "init"));
  fs::rename(t.dir / "_network.0.fully_connected_1.bias.npy", t.dir / "_network.0.net.0.bias.npy");
  CHECK(import_error(n, t.str()).empty());
  std::vector<float> other(200, 0.25f);
  runtime::write_npy((t.dir / "_network.0.fully_connected_1.bias.npy").string(), {200}, other.data());
  CHECK(import_error(n, t.str()).find("name the same tensor but hold different values") != std::string::npos);
}

TEST_CASE("set refuses an unknown key and a wrong shape and get returns what set wrote") {
  TsdDnn n;
  const std::vector<double> ok(200, 0.5), few(199, 0.5);
  CHECK_THROWS_WITH_AS(n.set("_network.0.batch_norm1.weight", {199}, few),
                       "tsd-dnn: tensor '_network.0.batch_norm1.weight' has shape (200,) in the network, (199,) was given",
                       Error);
  CHECK_THROWS_AS(n.set("_network.9.batch_norm1.weight", {200}, ok), Error);
  CHECK_THROWS_AS(n.get("nope"), Error);
  n.set("_network.0.batch_norm1.weight", {200}, ok);
  CHECK(n.get("_network.0.batch_norm1.weight") == ok);
  // A scalar buffer takes shape {} or {1} (the fixture files store it as (1,)).
  const std::vector<double> one{7.0};
  n.set("_network.0.batch_norm1.num_batches_tracked", {}, one);
  n.set("_network.0.batch_norm1.num_batches_tracked", {1}, one);
  CHECK(n.get("_network.0.batch_norm1.num_batches_tracked") == one);
  const std::vector<double> half{0.5};
  CHECK_THROWS_AS(n.set("_network.0.batch_norm1.num_batches_tracked", {}, half), Error);
}

TEST_CASE("two eval forwards and two networks from the same weights give identical outputs") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto a = make(net), b = make(net);
    import_state_dict(*a, model_dir(net, "init"));
    import_state_dict(*b, model_dir(net, "init"));
    const auto x = test::fixture_f32("models/" + net + "/eval/inputs.npy");
    const Outputs& o1 = a->forward(x.data(), 32, Mode::eval);
    const std::vector<float> first(o1.probabilities.data, o1.probabilities.data + o1.probabilities.dims.numel());
    const Outputs& o2 = a->forward(x.data(), 32, Mode::eval);
    CHECK(std::equal(first.begin(), first.end(), o2.probabilities.data));
    const Outputs& o3 = b->forward(x.data(), 32, Mode::eval);
    CHECK(std::equal(first.begin(), first.end(), o3.probabilities.data));
  }
}

TEST_CASE("a batch forward equals batch-1 forwards bit for bit, and predict equals both") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto n = make(net);
    import_state_dict(*n, model_dir(net, "init"));
    import_state_dict(*n, model_dir(net, "bn_after_train_forward"), StateSubset::buffers);
    const auto x = test::fixture_f32("models/" + net + "/eval/inputs.npy");
    const std::size_t in = n->input_size(), k = n->n_classes(), f = n->feature_size();
    const Outputs& ob = n->forward(x.data(), 32, Mode::eval);
    const std::vector<float> logits(ob.gesture_logits.data, ob.gesture_logits.data + 32 * k);
    const std::vector<float> feats(ob.features.data, ob.features.data + 32 * f);
    const std::vector<float> dom(ob.domain_logits.data, ob.domain_logits.data + 32 * 2);
    bool same = true;
    for (std::size_t i = 0; i < 32; ++i) {
      const Outputs& o1 = n->forward(x.data() + i * in, 1, Mode::eval);
      same = same && std::equal(o1.gesture_logits.data, o1.gesture_logits.data + k, logits.begin() + i * k);
      same = same && std::equal(o1.features.data, o1.features.data + f, feats.begin() + i * f);
      same = same && std::equal(o1.domain_logits.data, o1.domain_logits.data + 2, dom.begin() + i * 2);
    }
    CHECK_MESSAGE(same, net);
    // predict() in chunks of 5 (the last one of 2).
    n->reserve(5);
    auto m = make(net);
    import_state_dict(*m, model_dir(net, "init"));
    import_state_dict(*m, model_dir(net, "bn_after_train_forward"), StateSubset::buffers);
    m->reserve(5);
    std::vector<float> probs(32 * k);
    m->predict(x.data(), 32, probs.data());
    const Outputs& oa = n->forward(x.data(), 32, Mode::eval);
    CHECK(std::equal(probs.begin(), probs.end(), oa.probabilities.data));
  }
}

TEST_CASE("a batch-1 eval forward allocates nothing, for both networks") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto n = make(net);
    import_state_dict(*n, model_dir(net, "init"));
    const auto x = random_inputs(n->input_size(), 3);
    n->forward(x.data(), 1, Mode::eval);  // refreshes the cached weights once after the import
    const long before = model_test_allocations();
    for (int i = 0; i < 10; ++i) n->forward(x.data(), 1, Mode::eval);
    const long during = model_test_allocations() - before;  // read before CHECK_MESSAGE allocates its message
    CHECK_MESSAGE(during == 0, net);
    // After reserve(8), batches up to 8 allocate nothing either, in eval and train mode.
    n->reserve(8);
    const auto xb = random_inputs(8 * n->input_size(), 4);
    n->forward(xb.data(), 8, Mode::train);
    const long before8 = model_test_allocations();
    n->forward(xb.data(), 8, Mode::eval);
    n->forward(xb.data(), 3, Mode::train);
    n->forward(xb.data(), 1, Mode::eval);
    const long during8 = model_test_allocations() - before8;
    CHECK_MESSAGE(during8 == 0, net);
  }
}

TEST_CASE("dropout in train mode is seeded: the same seed gives the same outputs, eval mode has none") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto a = make(net), b = make(net);
    const auto x = random_inputs(4 * a->input_size(), 5);
    const Outputs& oa = a->forward(x.data(), 4, Mode::train);
    const std::vector<float> first(oa.features.data, oa.features.data + oa.features.dims.numel());
    const Outputs& ob = b->forward(x.data(), 4, Mode::train);
    CHECK(std::equal(first.begin(), first.end(), ob.features.data));
    // A second train forward draws new masks (and uses new running statistics only in eval).
    const Outputs& oa2 = a->forward(x.data(), 4, Mode::train);
    CHECK_FALSE(std::equal(first.begin(), first.end(), oa2.features.data));
  }
}

TEST_CASE("forward refuses a null input, batch 0, and a train-mode batch of 1") {
  TsdDnn n;
  const auto x = random_inputs(n.input_size(), 6);
  CHECK_THROWS_AS(n.forward(nullptr, 1, Mode::eval), Error);
  CHECK_THROWS_AS(n.forward(x.data(), 0, Mode::eval), Error);
  CHECK_THROWS_AS(n.forward(x.data(), 1, Mode::train), Error);
}

TEST_CASE("the networks take any class count and TSD input length") {
  TsdDnnConfig c;
  c.n_inputs = 77;  // not a TSD length (7 C (C + 1) / 2): any length works
  c.n_classes = 7;
  TsdDnn n(c);
  CHECK(n.shape("_network.0.fully_connected_1.weight_v") == Shape{200, 77});
  CHECK(n.shape("_output.weight") == Shape{7, 200});
  CHECK(n.parameter_count() == 77 * 200 + 4 * 200 + 2 * (200 * 200 + 800) + 7 * 201 + 2 * 201);
  const auto x = random_inputs(3 * 77, 7);
  const Outputs& o = n.forward(x.data(), 3, Mode::eval);
  CHECK(o.probabilities.dims == Dims{3, 1, 1, 7});
  for (std::size_t r = 0; r < 3; ++r) {
    double s = 0;
    for (std::size_t j = 0; j < 7; ++j) s += static_cast<double>(o.probabilities.data[r * 7 + j]);
    CHECK(s == doctest::Approx(1.0).epsilon(1e-6));
  }
  ConvNetConfig cc;
  cc.n_classes = 3;
  SpectrogramConvNet cn(cc);
  CHECK(cn.shape("_output.weight") == Shape{3, 128});
  CHECK(cn.feature_size() == 128);
}

}  // TEST_SUITE
