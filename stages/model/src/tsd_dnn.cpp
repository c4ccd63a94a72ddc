#include "myoflow/model/tsd_dnn.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

namespace {
const char* const k_prefix = "_network.";

std::uint64_t layer_seed(std::uint64_t seed, std::size_t i) noexcept {
  return seed ^ (0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(i) + 1));
}

const TsdDnnConfig& checked(const TsdDnnConfig& cfg) {
  if (cfg.n_classes == 0 || cfg.n_inputs == 0 || cfg.hidden.empty() ||
      std::find(cfg.hidden.begin(), cfg.hidden.end(), std::size_t{0}) != cfg.hidden.end())
    throw Error(Exit::usage, "tsd-dnn: {} classes, {} inputs, {} blocks: each must be >= 1, and no zero width",
                cfg.n_classes, cfg.n_inputs, cfg.hidden.size());
  return cfg;
}
}  // namespace

TsdDnn::TsdDnn(const TsdDnnConfig& cfg)
    : cfg_(checked(cfg)),
      head_({cfg.hidden.back(), cfg.n_classes, false, true}),
      reversal_(cfg.reversal_lambda),
      domain_({cfg.hidden.back(), n_domains, false, true}) {
  std::size_t in = cfg.n_inputs;
  blocks_.reserve(cfg.hidden.size());
  for (std::size_t b = 0; b < cfg.hidden.size(); ++b) {
    blocks_.push_back({Linear({in, cfg.hidden[b], true, true}), BatchNorm({cfg.hidden[b], cfg.bn_eps, cfg.bn_momentum}),
                       LeakyRelu(cfg.leaky_slope), Dropout({cfg.dropout, false, layer_seed(cfg.seed, b)}), {}});
    in = cfg.hidden[b];
  }
  initialise(cfg.seed);
  reserve(1);
}

void TsdDnn::initialise(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    blocks_[b].fc.initialise(rng);
    blocks_[b].bn.reset();
    blocks_[b].drop.reseed(layer_seed(seed, b));
  }
  head_.initialise(rng);
  domain_.initialise(rng);
}

void TsdDnn::set_bn_momentum(double momentum) {
  for (auto& b : blocks_) b.bn.set_momentum(momentum);
  cfg_.bn_momentum = momentum;
}

void TsdDnn::set_dropout(float p) {
  for (auto& b : blocks_) b.drop.set_probability(p);
  cfg_.dropout = p;
}

void TsdDnn::collect(std::vector<TensorRef>& out) {
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    blocks_[b].fc.collect(fmt::format("{}{}.fully_connected_1.", k_prefix, b), out);
    blocks_[b].bn.collect(fmt::format("{}{}.batch_norm1.", k_prefix, b), out);
  }
  head_.collect("_output.", out);
  domain_.collect("_output_discriminator.", out);
}

std::vector<std::pair<std::string, std::string>> TsdDnn::aliases() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    for (const char* s : {"bias", "weight_g", "weight_v"})
      out.emplace_back(fmt::format("{}{}.net.0.{}", k_prefix, b, s),
                       fmt::format("{}{}.fully_connected_1.{}", k_prefix, b, s));
    for (const char* s : {"weight", "bias", "running_mean", "running_var", "num_batches_tracked"})
      out.emplace_back(fmt::format("{}{}.net.1.{}", k_prefix, b, s),
                       fmt::format("{}{}.batch_norm1.{}", k_prefix, b, s));
  }
  return out;
}

void TsdDnn::reserve_layers(std::size_t max_batch) {
  x_.reserve(max_batch * cfg_.n_inputs);
  dfeat_.reserve(max_batch * feature_size());
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    blocks_[b].fc.reserve(max_batch);
    blocks_[b].bn.reserve(max_batch);
    blocks_[b].act.reserve(max_batch * cfg_.hidden[b]);
    blocks_[b].drop.reserve(max_batch * cfg_.hidden[b]);
  }
  head_.reserve(max_batch);
  domain_.reserve(max_batch);
}

void TsdDnn::run(const float* input, std::size_t batch, Mode mode, Outputs& out) {
  ConstTensorView a{input, {batch, 1, 1, cfg_.n_inputs}};
  if (mode == Mode::train) {
    x_.resize(a.dims);
    std::copy(input, input + a.dims.numel(), x_.data());
    a = x_.view();
  }
  for (auto& b : blocks_) {
    b.input = a;
    a = b.fc.forward(a, mode);
    a = b.bn.forward(a, mode);
    a = b.act.forward(a, mode);
    a = b.drop.forward(a, mode);
  }
  out.features = a;
  out.gesture_logits = head_.forward(a, mode);
  out.domain_logits = domain_.forward(reversal_.forward(a, mode), mode);
}

void TsdDnn::backprop(ConstTensorView features, ConstTensorView d_gesture, ConstTensorView d_domain,
                      float* d_input) {
  const ConstTensorView dh = head_.backward(features, d_gesture);
  const ConstTensorView dd = domain_.backward(features, d_domain);
  dfeat_.resize(features.dims);
  reversal_.backward(dd, dfeat_.view());
  for (std::size_t i = 0; i < dfeat_.dims().numel(); ++i) dfeat_.data()[i] += dh.data[i];
  ConstTensorView d = dfeat_.view();
  for (std::size_t k = blocks_.size(); k-- > 0;) {
    Block& b = blocks_[k];
    d = b.drop.backward(d);
    d = b.act.backward(d);
    d = b.bn.backward(d);
    d = b.fc.backward(b.input, d, k > 0 || d_input != nullptr);
  }
  if (d_input != nullptr) std::copy(d.data, d.data + d.dims.numel(), d_input);
}

void TsdDnn::layers_changed() noexcept {
  for (auto& b : blocks_) {
    b.fc.parameters_changed();
    b.bn.parameters_changed();
  }
  head_.parameters_changed();
  domain_.parameters_changed();
}

std::vector<float> TsdDnn::effective_weight(const std::string& layer) {
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    if (layer == fmt::format("{}{}.fully_connected_1", k_prefix, b) || layer == fmt::format("{}{}.net.0", k_prefix, b))
      return blocks_[b].fc.effective_weight();
  if (layer == "_output") return head_.effective_weight();
  if (layer == "_output_discriminator") return domain_.effective_weight();
  throw Error(Exit::usage, "tsd-dnn: no linear layer '{}'", layer);
}

}  // namespace myoflow::model
