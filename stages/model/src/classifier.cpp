#include "myoflow/model/classifier.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "myoflow/model/convnet.hpp"
#include "myoflow/model/lda.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include <fmt/ranges.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {
namespace {

bool all_finite(std::span<const float> x) noexcept {
  for (float v : x)
    if (!std::isfinite(v)) return false;
  return true;
}

std::int32_t argmax(std::span<const float> p) noexcept {
  std::size_t best = 0;
  for (std::size_t k = 1; k < p.size(); ++k)
    if (p[k] > p[best]) best = k;
  return static_cast<std::int32_t>(best);
}

Shape parse_shape(const ModelFile& f) {
  const std::string* text = f.meta.find_extra("input_shape");
  if (text == nullptr) throw Error(Exit::data, "{}: a network's model file needs the input_shape key", f.origin);
  Shape s;
  std::stringstream ss(*text);
  for (std::string item; std::getline(ss, item, ',');) {
    if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos)
      throw Error(Exit::data, "{}: input_shape '{}' is not a comma-separated list of sizes", f.origin, *text);
    s.push_back(std::stoul(item));
  }
  if (s.empty()) throw Error(Exit::data, "{}: input_shape is empty", f.origin);
  return s;
}

class NetworkClassifier final : public Classifier {
 public:
  NetworkClassifier(std::unique_ptr<Network> net, ModelMeta meta) : net_(std::move(net)), meta_(std::move(meta)) {
    net_->reserve(1);
  }
  const ModelMeta& meta() const noexcept override { return meta_; }
  std::size_t n_inputs() const noexcept override { return net_->input_size(); }
  std::size_t n_classes() const noexcept override { return net_->n_classes(); }
  std::int32_t classify(std::span<const float> x, std::span<float> p) noexcept override {
    if (x.size() != n_inputs() || p.size() < n_classes() || !all_finite(x)) return -1;
    try {
      const Outputs& o = net_->forward(x.data(), 1, Mode::eval);  // preallocated: does not throw for batch 1
      for (std::size_t k = 0; k < n_classes(); ++k) p[k] = o.probabilities.data[k];
    } catch (...) {
      return -1;
    }
    return argmax(p.first(n_classes()));
  }
  void classify_batch(const float* x, std::size_t n, float* p) override {
    for (std::size_t i = 0; i < n; ++i)
      if (!all_finite({x + i * n_inputs(), n_inputs()}))
        throw Error(Exit::data, "window {} has a NaN or infinite feature value", i);
    net_->predict(x, n, p);
  }

 private:
  std::unique_ptr<Network> net_;
  ModelMeta meta_;
};

class LdaClassifier final : public Classifier {
 public:
  LdaClassifier(Lda lda, ModelMeta meta) : lda_(std::move(lda)), meta_(std::move(meta)) {}
  const ModelMeta& meta() const noexcept override { return meta_; }
  std::size_t n_inputs() const noexcept override { return lda_.n_features(); }
  std::size_t n_classes() const noexcept override { return lda_.n_classes(); }
  std::int32_t classify(std::span<const float> x, std::span<float> p) noexcept override { return lda_.predict_one(x, p); }
  void classify_batch(const float* x, std::size_t n, float* p) override {
    for (std::size_t i = 0; i < n; ++i)
      if (lda_.predict_one({x + i * n_inputs(), n_inputs()}, {p + i * n_classes(), n_classes()}) < 0)
        throw Error(Exit::data, "window {} has a NaN or infinite feature value", i);
  }

 private:
  Lda lda_;
  ModelMeta meta_;
};

}  // namespace

ModelFile to_model_file(const Network& net, ModelMeta meta) {
  meta.architecture = net.architecture();
  const std::string shape = fmt::format("{}", fmt::join(net.input_shape(), ","));
  meta.extra.erase(std::remove_if(meta.extra.begin(), meta.extra.end(), [](const auto& kv) { return kv.first == "input_shape"; }),
                   meta.extra.end());
  meta.extra.emplace_back("input_shape", shape);
  if (meta.class_names.size() != net.n_classes())
    throw Error(Exit::data, "the model has {} classes but {} class names are given", net.n_classes(), meta.class_names.size());
  ModelFile f;
  f.meta = std::move(meta);
  for (const auto& key : net.state_names()) {
    NamedTensor t;
    t.name = key;
    for (std::size_t d : net.shape(key)) t.shape.push_back(static_cast<std::uint32_t>(d));
    for (double v : net.get(key)) t.values.push_back(static_cast<float>(v));
    f.tensors.push_back(std::move(t));
  }
  return f;
}

std::unique_ptr<Network> network_from_model_file(const ModelFile& f) {
  const Shape in = parse_shape(f);
  std::unique_ptr<Network> net;
  if (f.meta.architecture == "spectrogram-convnet") {
    if (in.size() != 3) throw Error(Exit::data, "{}: a ConvNet's input_shape has 3 sizes", f.origin);
    ConvNetConfig c;
    c.n_classes = f.meta.n_classes();
    c.in_channels = in[0];
    c.in_height = in[1];
    c.in_width = in[2];
    net = std::make_unique<SpectrogramConvNet>(c);
  } else if (f.meta.architecture == "tsd-dnn") {
    if (in.size() != 1) throw Error(Exit::data, "{}: a TSD DNN's input_shape has 1 size", f.origin);
    TsdDnnConfig c;
    c.n_classes = f.meta.n_classes();
    c.n_inputs = in[0];
    net = std::make_unique<TsdDnn>(c);
  } else {
    throw Error(Exit::data, "{}: architecture '{}' is not a network myoflow knows (spectrogram-convnet, tsd-dnn)",
                f.origin, f.meta.architecture);
  }
  const auto names = net->state_names();
  for (const auto& key : names) {
    const NamedTensor* t = f.find(key);
    if (t == nullptr) throw Error(Exit::data, "{}: tensor '{}' of a {} is missing", f.origin, key, f.meta.architecture);
    try {
      net->set(key, Shape(t->shape.begin(), t->shape.end()), std::span<const float>(t->values));
    } catch (const Error& e) {
      throw Error(Exit::data, "{}: {}", f.origin, e.what());
    }
  }
  if (f.tensors.size() != names.size())
    throw Error(Exit::data, "{}: {} tensors where a {} has {}", f.origin, f.tensors.size(), f.meta.architecture, names.size());
  net->parameters_changed();
  return net;
}

std::unique_ptr<Classifier> make_classifier(const ModelFile& f) {
  if (f.meta.architecture == "lda") return std::make_unique<LdaClassifier>(Lda::from_model_file(f), f.meta);
  return std::make_unique<NetworkClassifier>(network_from_model_file(f), f.meta);
}

}  // namespace myoflow::model
