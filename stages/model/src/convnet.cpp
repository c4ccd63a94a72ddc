#include "myoflow/model/convnet.hpp"

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

namespace {
const char* const k_prefix = "_network_TCN.";

std::uint64_t layer_seed(std::uint64_t seed, std::size_t i) noexcept {
  return seed ^ (0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(i) + 1));
}

Conv2d make_conv(const ConvNetConfig& cfg, std::size_t b, std::size_t& c, std::size_t& h, std::size_t& w) {
  const auto [kh, kw] = cfg.kernel_sizes[b];
  if (kh > h || kw > w)
    throw Error(Exit::usage, "spectrogram-convnet: block {} kernel {} x {} is larger than its input {} x {}", b + 1, kh,
                kw, h, w);
  Conv2d conv({c, cfg.kernels[b], kh, kw, true, true}, h, w);
  c = cfg.kernels[b];
  h = h - kh + 1;
  w = w - kw + 1;
  return conv;
}

const ConvNetConfig& checked(const ConvNetConfig& cfg) {
  if (cfg.n_classes == 0 || cfg.kernels.empty() || cfg.kernels.size() != cfg.kernel_sizes.size())
    throw Error(Exit::usage, "spectrogram-convnet: {} classes, {} kernel counts and {} kernel sizes: need >= 1 class "
                "and as many counts as sizes", cfg.n_classes, cfg.kernels.size(), cfg.kernel_sizes.size());
  return cfg;
}
}  // namespace

SpectrogramConvNet::SpectrogramConvNet(const ConvNetConfig& cfg)
    : cfg_(checked(cfg)),
      head_({cfg.kernels.back(), cfg.n_classes, false, true}),
      reversal_(cfg.reversal_lambda),
      domain_({cfg.kernels.back(), n_domains, false, true}) {
  std::size_t c = cfg.in_channels, h = cfg.in_height, w = cfg.in_width;
  blocks_.reserve(cfg.kernels.size());
  for (std::size_t b = 0; b < cfg.kernels.size(); ++b) {
    Conv2d conv = make_conv(cfg, b, c, h, w);
    blocks_.push_back({std::move(conv), BatchNorm({c, cfg.bn_eps, cfg.bn_momentum}), LeakyRelu(cfg.leaky_slope),
                       Dropout({cfg.dropout, true, layer_seed(cfg.seed, b)}), {}});
  }
  initialise(cfg.seed);
  reserve(1);
}

void SpectrogramConvNet::initialise(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    blocks_[b].conv.initialise(rng);
    blocks_[b].bn.reset();
    blocks_[b].drop.reseed(layer_seed(seed, b));
  }
  head_.initialise(rng);
  domain_.initialise(rng);
}

void SpectrogramConvNet::set_bn_momentum(double momentum) {
  for (auto& b : blocks_) b.bn.set_momentum(momentum);
  cfg_.bn_momentum = momentum;
}

void SpectrogramConvNet::set_dropout(float p) {
  for (auto& b : blocks_) b.drop.set_probability(p);
  cfg_.dropout = p;
}

void SpectrogramConvNet::collect(std::vector<TensorRef>& out) {
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    blocks_[b].conv.collect(fmt::format("{}{}.conv1.", k_prefix, b), out);
    blocks_[b].bn.collect(fmt::format("{}{}.batch_norm1.", k_prefix, b), out);
  }
  head_.collect("_output.", out);
  domain_.collect("_output_discriminator.", out);
}

std::vector<std::pair<std::string, std::string>> SpectrogramConvNet::aliases() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    for (const char* s : {"bias", "weight_g", "weight_v"})
      out.emplace_back(fmt::format("{}{}.net.0.{}", k_prefix, b, s), fmt::format("{}{}.conv1.{}", k_prefix, b, s));
    for (const char* s : {"weight", "bias", "running_mean", "running_var", "num_batches_tracked"})
      out.emplace_back(fmt::format("{}{}.net.1.{}", k_prefix, b, s),
                       fmt::format("{}{}.batch_norm1.{}", k_prefix, b, s));
  }
  return out;
}

void SpectrogramConvNet::reserve_layers(std::size_t max_batch) {
  x_.reserve(max_batch * input_size());
  for (auto& b : blocks_) {
    const std::size_t numel = b.conv.output_dims(max_batch).numel();
    b.conv.reserve(max_batch);
    b.bn.reserve(b.conv.output_dims(max_batch).rows());
    b.act.reserve(numel);
    b.drop.reserve(numel);
  }
  pool_.reserve(max_batch * feature_size(), blocks_.back().conv.output_dims(max_batch).numel());
  dfeat_.reserve(max_batch * feature_size());
  head_.reserve(max_batch);
  domain_.reserve(max_batch);
}

void SpectrogramConvNet::run(const float* input, std::size_t batch, Mode mode, Outputs& out) {
  // NCHW (B, C, H, W) -> NHWC (B, H, W, C).
  const std::size_t c = cfg_.in_channels, h = cfg_.in_height, w = cfg_.in_width;
  x_.resize({batch, h, w, c});
  float* x = x_.data();
  for (std::size_t i = 0; i < batch; ++i) {
    const float* src = input + i * c * h * w;
    float* dst = x + i * c * h * w;
    for (std::size_t ch = 0; ch < c; ++ch)
      for (std::size_t p = 0; p < h * w; ++p) dst[p * c + ch] = src[ch * h * w + p];
  }
  ConstTensorView a = x_.view();
  for (auto& b : blocks_) {
    b.input = a;
    a = b.conv.forward(a, mode);
    a = b.bn.forward(a, mode);
    a = b.act.forward(a, mode);
    a = b.drop.forward(a, mode);
  }
  out.features = pool_.forward(a, mode);
  out.gesture_logits = head_.forward(out.features, mode);
  out.domain_logits = domain_.forward(reversal_.forward(out.features, mode), mode);
}

void SpectrogramConvNet::backprop(ConstTensorView features, ConstTensorView d_gesture, ConstTensorView d_domain,
                                  float* d_input) {
  const ConstTensorView dh = head_.backward(features, d_gesture);
  const ConstTensorView dd = domain_.backward(features, d_domain);
  dfeat_.resize(features.dims);
  reversal_.backward(dd, dfeat_.view());
  for (std::size_t i = 0; i < dfeat_.dims().numel(); ++i) dfeat_.data()[i] += dh.data[i];
  ConstTensorView d = pool_.backward(dfeat_.view());
  for (std::size_t k = blocks_.size(); k-- > 0;) {
    Block& b = blocks_[k];
    d = b.drop.backward(d);
    d = b.act.backward(d);
    d = b.bn.backward(d);
    d = b.conv.backward(b.input, d, k > 0 || d_input != nullptr);
  }
  if (d_input == nullptr) return;
  // NHWC (B, H, W, C) -> NCHW (B, C, H, W).
  const std::size_t c = cfg_.in_channels, hw = cfg_.in_height * cfg_.in_width;
  for (std::size_t i = 0; i < d.dims.n; ++i) {
    const float* src = d.data + i * c * hw;
    float* dst = d_input + i * c * hw;
    for (std::size_t ch = 0; ch < c; ++ch)
      for (std::size_t p = 0; p < hw; ++p) dst[ch * hw + p] = src[p * c + ch];
  }
}

void SpectrogramConvNet::layers_changed() noexcept {
  for (auto& b : blocks_) {
    b.conv.parameters_changed();
    b.bn.parameters_changed();
  }
  head_.parameters_changed();
  domain_.parameters_changed();
}

std::vector<float> SpectrogramConvNet::effective_weight(const std::string& layer) {
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    if (layer == fmt::format("{}{}.conv1", k_prefix, b) || layer == fmt::format("{}{}.net.0", k_prefix, b))
      return blocks_[b].conv.effective_weight();
  if (layer == "_output") return head_.effective_weight();
  if (layer == "_output_discriminator") return domain_.effective_weight();
  throw Error(Exit::usage, "spectrogram-convnet: no conv or linear layer '{}'", layer);
}

}  // namespace myoflow::model
