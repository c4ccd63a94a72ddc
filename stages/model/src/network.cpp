#include "myoflow/model/network.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "myoflow/model/softmax.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

std::string shape_string(const Shape& shape) {
  if (shape.size() == 1) return fmt::format("({},)", shape[0]);
  return fmt::format("({})", fmt::join(shape, ", "));
}

std::size_t shape_numel(const Shape& shape) noexcept {
  std::size_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

void Network::reserve(std::size_t max_batch) {
  max_batch = std::max<std::size_t>(max_batch, 1);
  reserve_layers(max_batch);
  probabilities_.reserve(max_batch * n_classes());
  reserved_ = std::max(reserved_, max_batch);
}

const Outputs& Network::forward(const float* input, std::size_t batch, Mode mode) {
  if (input == nullptr || batch == 0)
    throw Error(Exit::usage, "{}: forward needs an input and at least one example (batch {})", architecture(), batch);
  if (batch > reserved_) reserve(batch);
  run(input, batch, mode, outputs_);
  probabilities_.resize(outputs_.gesture_logits.dims);
  softmax(outputs_.gesture_logits, probabilities_.view());
  outputs_.probabilities = probabilities_.view();
  return outputs_;
}

void Network::predict(const float* inputs, std::size_t n, float* probabilities) {
  const std::size_t chunk = std::max<std::size_t>(reserved_, 1), in = input_size(), k = n_classes();
  for (std::size_t i = 0; i < n; i += chunk) {
    const std::size_t b = std::min(chunk, n - i);
    const Outputs& o = forward(inputs + i * in, b, Mode::eval);
    std::memcpy(probabilities + i * k, o.probabilities.data, b * k * sizeof(float));
  }
}

// collect() only reads the layers' addresses; the refs' pointers are used for writing only by
// the non-const members below.
std::vector<TensorRef> Network::refs() const {
  std::vector<TensorRef> out;
  const_cast<Network*>(this)->collect(out);
  return out;
}

std::string Network::canonical_name(const std::string& key) const {
  for (const auto& [alias, name] : aliases())
    if (alias == key) return name;
  return key;
}

TensorRef Network::ref(const std::string& key) const {
  const std::string name = canonical_name(key);
  for (auto& r : refs())
    if (r.name == name) return r;
  throw Error(Exit::usage, "{}: no tensor '{}' in this network", architecture(), key);
}

namespace {
std::vector<std::string> names_of(const std::vector<TensorRef>& refs, bool params, bool buffers) {
  std::vector<std::string> out;
  for (const auto& r : refs)
    if ((r.kind == TensorKind::parameter && params) || (r.kind == TensorKind::buffer && buffers)) out.push_back(r.name);
  return out;
}
bool same_shape(const Shape& a, const Shape& b) {
  if (a == b) return true;
  const auto scalar = [](const Shape& s) { return s.empty() || (s.size() == 1 && s[0] == 1); };
  return scalar(a) && scalar(b);
}
}  // namespace

std::vector<std::string> Network::state_names() const { return names_of(refs(), true, true); }
std::vector<std::string> Network::parameter_names() const { return names_of(refs(), true, false); }
std::vector<std::string> Network::buffer_names() const { return names_of(refs(), false, true); }

bool Network::contains(const std::string& key) const {
  const std::string name = canonical_name(key);
  for (const auto& r : refs())
    if (r.name == name) return true;
  return false;
}

Shape Network::shape(const std::string& key) const { return ref(key).shape; }
TensorKind Network::kind(const std::string& key) const { return ref(key).kind; }

std::vector<double> Network::get(const std::string& key) const {
  const TensorRef r = ref(key);
  std::vector<double> out(r.numel());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = r.f32 != nullptr ? static_cast<double>(r.f32[i]) : static_cast<double>(r.i64[i]);
  return out;
}

std::string Network::refusal(const std::string& key, const Shape& given, std::span<const double> values) const {
  if (!contains(key)) return fmt::format("{}: no tensor '{}' in this network", architecture(), key);
  const TensorRef r = ref(key);
  if (!same_shape(r.shape, given))
    return fmt::format("{}: tensor '{}' has shape {} in the network, {} was given", architecture(), key,
                       shape_string(r.shape), shape_string(given));
  if (values.size() != r.numel())
    return fmt::format("{}: tensor '{}' of shape {} takes {} values, {} were given", architecture(), key,
                       shape_string(r.shape), r.numel(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      return fmt::format("{}: tensor '{}' holds a non-finite value ({}) at flat index {}", architecture(), key,
                         values[i], i);
    if (r.i64 != nullptr && (values[i] != std::floor(values[i]) || values[i] < 0.0))
      return fmt::format("{}: tensor '{}' is a count, {} at flat index {} is not", architecture(), key, values[i], i);
  }
  return {};
}

void Network::set(const std::string& key, const Shape& given, std::span<const double> values) {
  if (const std::string why = refusal(key, given, values); !why.empty()) throw Error(why, Exit::data);
  const TensorRef r = ref(key);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (r.f32 != nullptr)
      r.f32[i] = static_cast<float>(values[i]);
    else
      r.i64[i] = static_cast<std::int64_t>(values[i]);
  }
  parameters_changed();
}

void Network::set(const std::string& key, const Shape& given, std::span<const float> values) {
  std::vector<double> v(values.begin(), values.end());
  set(key, given, std::span<const double>(v));
}

std::span<float> Network::tensor_data(const std::string& key) {
  const TensorRef r = ref(key);
  if (r.f32 == nullptr) throw Error(Exit::usage, "{}: tensor '{}' is not a float tensor", architecture(), key);
  parameters_changed();
  return {r.f32, r.numel()};
}

void Network::parameters_changed() noexcept { layers_changed(); }

std::size_t Network::parameter_count() const {
  std::size_t n = 0;
  for (const auto& r : refs())
    if (r.kind == TensorKind::parameter) n += r.numel();
  return n;
}

}  // namespace myoflow::model
