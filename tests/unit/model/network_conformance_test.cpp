// The two networks against the PyTorch fixtures (models/convnet, models/tsd_dnn), loaded through
// the import path. Float32 port: the manifests give atol ~1e-4 for outputs (PyTorch float32 itself
// differs by up to 4.7e-7); batch-norm buffers are checked relative to their size, see below.

#include <doctest/doctest.h>

#include <cmath>
#include <memory>

#include "myoflow/model/convnet.hpp"
#include "myoflow/model/state_dict.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "network_fixture.hpp"

using namespace myoflow;
using namespace myoflow::model;
using test::fixture;
using test::model_dir;

namespace {

constexpr double k_output_atol = 1e-4;  // manifests: "float32 port: atol ~1e-4"
// BN buffers: the manifest's rtol 1e-9 is for a double port. Here the batch statistics are of
// float32 activations: running_var is checked relative to itself (measured <= 4.5e-6), and
// running_mean relative to the channel's standard deviation sqrt(running_var), the scale that
// matters after normalisation (a mean near 0 has no meaningful relative error; measured <= 6e-7).
constexpr double k_bn_var_rtol = 2e-5;
constexpr double k_bn_mean_tol_per_std = 1e-5;

std::unique_ptr<Network> make(const std::string& name) {
  if (name == "convnet") return std::make_unique<SpectrogramConvNet>();
  return std::make_unique<TsdDnn>();
}

void check_outputs(const Outputs& o, const std::string& net, const std::string& folder) {
  const double e_logits = test::max_abs_error(o.gesture_logits, fixture("models/" + net + "/" + folder + "/gesture_logits.npy").values);
  const double e_soft = test::max_abs_error(o.probabilities, fixture("models/" + net + "/" + folder + "/softmax.npy").values);
  const double e_feat = test::max_abs_error(o.features, fixture("models/" + net + "/" + folder + "/features.npy").values);
  const double e_dom = test::max_abs_error(o.domain_logits, fixture("models/" + net + "/" + folder + "/domain_logits.npy").values);
  MESSAGE(net << " " << folder << " max abs error: logits " << e_logits << ", softmax " << e_soft << ", features "
              << e_feat << ", domain " << e_dom);
  CHECK(e_logits <= k_output_atol);
  CHECK(e_soft <= k_output_atol);
  CHECK(e_feat <= k_output_atol);
  CHECK(e_dom <= k_output_atol);
}

/// Mean cross-entropy of (rows, k) logits against labels, in double.
double cross_entropy(ConstTensorView logits, const std::vector<double>& labels) {
  const std::size_t k = logits.dims.c;
  double total = 0.0;
  for (std::size_t r = 0; r < logits.dims.n; ++r) {
    const float* z = logits.data + r * k;
    double mx = static_cast<double>(z[0]);
    for (std::size_t j = 1; j < k; ++j) mx = std::max(mx, static_cast<double>(z[j]));
    double s = 0.0;
    for (std::size_t j = 0; j < k; ++j) s += std::exp(static_cast<double>(z[j]) - mx);
    total += mx + std::log(s) - static_cast<double>(z[static_cast<std::size_t>(labels[r])]);
  }
  return total / static_cast<double>(logits.dims.n);
}

}  // namespace

TEST_SUITE("model.networks") {

TEST_CASE("eval outputs of both networks from the fixture init weights match PyTorch within atol 1e-4") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto n = make(net);
    import_state_dict(*n, model_dir(net, "init"));
    const auto x = test::fixture_f32("models/" + net + "/eval/inputs.npy");
    const std::size_t batch = x.size() / n->input_size();
    REQUIRE(batch == 32);
    check_outputs(n->forward(x.data(), batch, Mode::eval), net, "eval");
  }
}

TEST_CASE("the ConvNet block-1 effective weight g v / norm of v matches effective/ within rtol 1e-6") {
  SpectrogramConvNet n;
  import_state_dict(n, model_dir("convnet", "init"));
  const auto want = fixture("models/convnet/effective/_network_TCN.0.conv1.weight.npy");
  const auto w = n.effective_weight("_network_TCN.0.conv1");
  REQUIRE(w.size() == want.values.size());
  const double e = test::max_rel_error({w.begin(), w.end()}, want.values, 1e-3);
  MESSAGE("effective weight max relative error " << e);
  CHECK(e <= 1e-6);
}

TEST_CASE("one train-mode forward with p 0 leaves the fixture's batch-norm buffers, momentum 0.99") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto n = make(net);
    import_state_dict(*n, model_dir(net, "init"));
    n->set_dropout(0.0f);
    const auto x = test::fixture_f32("models/" + net + "/train/inputs.npy");
    const Outputs& o = n->forward(x.data(), 32, Mode::train);

    double worst_var = 0.0, worst_mean = 0.0;
    for (const auto& key : n->buffer_names()) {
      const std::string dir = "models/" + net + "/bn_after_train_forward/";
      const auto want = fixture(dir + key + ".npy").values;
      const auto got = n->get(key);
      if (key.ends_with("num_batches_tracked")) {
        REQUIRE(got.size() == 1);
        CHECK(got[0] == want[0]);
        CHECK(got[0] == 1.0);
      } else if (key.ends_with("running_var")) {
        const double e = test::max_rel_error(got, want);
        worst_var = std::max(worst_var, e);
        CHECK_MESSAGE(e <= k_bn_var_rtol, key << " relative error " << e);
      } else {
        const std::string var_key = key.substr(0, key.size() - 4) + "var";  // running_mean -> running_var
        const auto var = fixture(dir + var_key + ".npy").values;
        REQUIRE(got.size() == want.size());
        double e = 0.0;
        for (std::size_t i = 0; i < got.size(); ++i) e = std::max(e, std::abs(got[i] - want[i]) / std::sqrt(var[i]));
        worst_mean = std::max(worst_mean, e);
        CHECK_MESSAGE(e <= k_bn_mean_tol_per_std, key << " error / std " << e);
      }
    }
    MESSAGE(net << " BN buffers after one train forward: running_var max relative error " << worst_var
                << ", running_mean max error / channel std " << worst_mean);

    // The train-mode outputs and the loss L = CE_g + 0.1 CE_d (stored for debugging).
    const double e_logits = test::max_abs_error(o.gesture_logits, fixture("models/" + net + "/train/gesture_logits.npy").values);
    const double e_feat = test::max_abs_error(o.features, fixture("models/" + net + "/train/features.npy").values);
    const double e_dom = test::max_abs_error(o.domain_logits, fixture("models/" + net + "/train/domain_logits.npy").values);
    const auto loss = fixture("models/" + net + "/train/loss.npy").values;
    const double ce_g = cross_entropy(o.gesture_logits, fixture("models/" + net + "/train/gesture_labels.npy").values);
    const double ce_d = cross_entropy(o.domain_logits, fixture("models/" + net + "/train/domain_labels.npy").values);
    MESSAGE(net << " train forward max abs error: logits " << e_logits << ", features " << e_feat << ", domain "
                << e_dom << "; loss error " << std::abs(ce_g + 0.1 * ce_d - loss[0]));
    CHECK(e_logits <= k_output_atol);
    CHECK(e_feat <= k_output_atol);
    CHECK(e_dom <= k_output_atol);
    CHECK(std::abs(ce_g - loss[1]) <= 1e-5);
    CHECK(std::abs(ce_d - loss[2]) <= 1e-5);
    CHECK(std::abs(ce_g + 0.1 * ce_d - loss[0]) <= 1e-5);
  }
}

TEST_CASE("eval outputs with the Adam-step parameters and the trained buffers match after_step_eval") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto n = make(net);
    import_state_dict(*n, model_dir(net, "init"));
    import_state_dict(*n, model_dir(net, "bn_after_train_forward"), StateSubset::buffers);
    import_state_dict(*n, model_dir(net, "adam_step"), StateSubset::parameters);
    const auto x = test::fixture_f32("models/" + net + "/eval/inputs.npy");
    check_outputs(n->forward(x.data(), 32, Mode::eval), net, "after_step_eval");
  }
}

TEST_CASE("parameter counts are 205645 for the ConvNet and 162013 for the TSD DNN with 11 classes") {
  CHECK(SpectrogramConvNet().parameter_count() == 205645);
  CHECK(TsdDnn().parameter_count() == 162013);
  // Reference notes section 2: 7 classes, both heads.
  ConvNetConfig c7;
  c7.n_classes = 7;
  CHECK(SpectrogramConvNet(c7).parameter_count() == 205129);
  // The count is the sum over the parameters, none of the buffers.
  SpectrogramConvNet n;
  std::size_t sum = 0;
  for (const auto& k : n.parameter_names()) sum += shape_numel(n.shape(k));
  CHECK(sum == n.parameter_count());
  MESSAGE("parameter counts: convnet " << n.parameter_count() << ", tsd-dnn " << TsdDnn().parameter_count());
}

TEST_CASE("the state_dict keys are exactly the fixture's init files, in both networks") {
  for (const std::string net : {"convnet", "tsd_dnn"}) {
    auto n = make(net);
    std::size_t found = 0;
    for (const auto& key : n->state_names()) {
      const auto a = fixture("models/" + net + "/init/" + key + ".npy");
      const Shape s(a.shape.begin(), a.shape.end());
      CHECK_MESSAGE(n->refusal(key, s, a.values).empty(), key);
      ++found;
    }
    std::size_t files = 0;
    for (const auto& e : std::filesystem::directory_iterator(model_dir(net, "init")))
      files += e.path().extension() == ".npy" ? 1 : 0;
    CHECK(found == files);
    CHECK(n->buffer_names().size() == 3 * (net == "convnet" ? 4u : 3u));  // running_mean, running_var, count
  }
}

}  // TEST_SUITE
