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
  d_gesture_.reserve(max_batch * n_classes());
  d_domain_.reserve(max_batch * n_domains);
  input_numel_ = input_size();
  dinput_.reserve(max_batch * input_numel_);
  reserved_ = std::max(reserved_, max_batch);
}

const Outputs& Network::forward(const float* input, std::size_t batch, Mode mode) {
  if (input == nullptr || batch == 0)
    throw Error(Exit::usage, "{}: forward needs an input and at least one example (batch {})", architecture(), batch);
  if (batch > reserved_) reserve(batch);
  run(input, batch, mode, outputs_);
  last_mode_ = mode;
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

namespace {
/// Adds scale * mean CE of (rows, k) logits and writes scale * dCE/dlogits = scale * (p - onehot) / rows.
double cross_entropy_backward(ConstTensorView logits, std::span<const int> labels, double scale, TensorView dz) {
  const std::size_t rows = logits.dims.n, k = logits.dims.c;
  const double inv_rows = 1.0 / static_cast<double>(rows);
  double total = 0.0;
  for (std::size_t r = 0; r < rows; ++r) {
    const float* z = logits.data + r * k;
    float* d = dz.data + r * k;
    double mx = static_cast<double>(z[0]);
    for (std::size_t j = 1; j < k; ++j) mx = std::max(mx, static_cast<double>(z[j]));
    double s = 0.0;
    for (std::size_t j = 0; j < k; ++j) s += std::exp(static_cast<double>(z[j]) - mx);
    const auto label = static_cast<std::size_t>(labels[r]);
    total += mx + std::log(s) - static_cast<double>(z[label]);
    for (std::size_t j = 0; j < k; ++j) {
      const double p = std::exp(static_cast<double>(z[j]) - mx) / s;
      d[j] = static_cast<float>(scale * inv_rows * (p - (j == label ? 1.0 : 0.0)));
    }
  }
  return total * inv_rows;
}

// Takes the network (not its name) so that the name string is only built on failure.
void check_labels(const Network& net, const char* what, std::span<const int> labels, std::size_t batch,
                  std::size_t k) {
  if (labels.size() != batch)
    throw Error(Exit::usage, "{}: backward got {} {} labels for a batch of {}", net.architecture(), labels.size(),
                what, batch);
  for (std::size_t i = 0; i < batch; ++i)
    if (labels[i] < 0 || static_cast<std::size_t>(labels[i]) >= k)
      throw Error(Exit::usage, "{}: {} label {} of example {} is outside [0, {})", net.architecture(), what,
                  labels[i], i, k);
}
}  // namespace

double Network::backward(std::span<const int> gesture_labels, std::span<const int> domain_labels,
                         double domain_weight) {
  const std::size_t batch = outputs_.gesture_logits.dims.n;
  if (last_mode_ != Mode::train || batch == 0)
    throw Error(Exit::usage, "{}: backward needs a train-mode forward first", architecture());
  check_labels(*this, "gesture", gesture_labels, batch, n_classes());
  const bool domain = domain_weight != 0.0;
  if (domain) check_labels(*this, "domain", domain_labels, batch, n_domains);
  d_gesture_.resize(outputs_.gesture_logits.dims);
  d_domain_.resize(outputs_.domain_logits.dims);
  double loss = cross_entropy_backward(outputs_.gesture_logits, gesture_labels, 1.0, d_gesture_.view());
  if (domain)
    loss += domain_weight * cross_entropy_backward(outputs_.domain_logits, domain_labels, domain_weight, d_domain_.view());
  else
    std::fill(d_domain_.data(), d_domain_.data() + d_domain_.dims().numel(), 0.0f);
  // {batch, 1, 1, input_numel_}: input_size() would build a Shape (allocate).
  dinput_.resize({input_gradient_ ? batch : 0, 1, 1, input_numel_});
  backprop(outputs_.features, d_gesture_.view(), d_domain_.view(), input_gradient_ ? dinput_.data() : nullptr);
  return loss;
}

void Network::backward_logits(std::span<const float> d_gesture, std::span<const float> d_domain) {
  backward_from_logits(d_gesture, d_domain, input_gradient_);
}

void Network::backward_from_logits(std::span<const float> d_gesture, std::span<const float> d_domain,
                                   bool input_gradient) {
  const std::size_t batch = outputs_.gesture_logits.dims.n;
  if (last_mode_ != Mode::train || batch == 0)
    throw Error(Exit::usage, "{}: backward needs a train-mode forward first", architecture());
  if (d_gesture.size() != outputs_.gesture_logits.dims.numel() ||
      (!d_domain.empty() && d_domain.size() != outputs_.domain_logits.dims.numel()))
    throw Error(Exit::usage, "{}: backward got {} gesture and {} domain gradient values for a batch of {}",
                architecture(), d_gesture.size(), d_domain.size(), batch);
  d_gesture_.resize(outputs_.gesture_logits.dims);
  d_domain_.resize(outputs_.domain_logits.dims);
  std::copy(d_gesture.begin(), d_gesture.end(), d_gesture_.data());
  if (d_domain.empty())
    std::fill(d_domain_.data(), d_domain_.data() + d_domain_.dims().numel(), 0.0f);
  else
    std::copy(d_domain.begin(), d_domain.end(), d_domain_.data());
  dinput_.resize({input_gradient ? batch : 0, 1, 1, input_numel_});
  backprop(outputs_.features, d_gesture_.view(), d_domain_.view(), input_gradient ? dinput_.data() : nullptr);
}

void Network::input_gradient_only(std::span<const float> d_gesture, std::span<const float> d_domain) {
  // The layers always accumulate parameter gradients; keeping a copy and putting it back costs
  // two passes over the parameters, far less than the backward itself. The views are built on
  // the first call (refs() allocates), so later calls do not allocate.
  if (grad_views_.empty()) {
    std::size_t total = 0;
    for (const auto& r : refs())
      if (r.grad != nullptr) {
        grad_views_.emplace_back(r.grad, r.numel());
        total += r.numel();
      }
    grad_stash_.resize(total);
  }
  float* at = grad_stash_.data();
  for (const auto& g : grad_views_) at = std::copy(g.begin(), g.end(), at);
  backward_from_logits(d_gesture, d_domain, true);
  at = grad_stash_.data();
  for (const auto& g : grad_views_) {
    std::copy(at, at + g.size(), g.begin());
    at += g.size();
  }
}

void Network::snapshot(Snapshot& out) const {
  out.values.clear();
  out.counters.clear();
  for (const auto& r : refs()) {
    if (r.f32 != nullptr) out.values.insert(out.values.end(), r.f32, r.f32 + r.numel());
    if (r.i64 != nullptr) out.counters.insert(out.counters.end(), r.i64, r.i64 + r.numel());
  }
}

void Network::restore(const Snapshot& s) {
  std::size_t nf = 0, ni = 0;
  const std::vector<TensorRef> all = refs();
  for (const auto& r : all) (r.f32 != nullptr ? nf : ni) += r.numel();
  if (nf != s.values.size() || ni != s.counters.size())
    throw Error(Exit::usage, "{}: a snapshot of {} values and {} counters does not fit this network ({} and {})",
                architecture(), s.values.size(), s.counters.size(), nf, ni);
  std::size_t f = 0, i = 0;
  for (const auto& r : all) {
    if (r.f32 != nullptr) {
      std::copy(s.values.data() + f, s.values.data() + f + r.numel(), r.f32);
      f += r.numel();
    } else {
      std::copy(s.counters.data() + i, s.counters.data() + i + r.numel(), r.i64);
      i += r.numel();
    }
  }
  parameters_changed();
}

std::span<float> Network::gradient(const std::string& key) {
  const TensorRef r = ref(key);
  if (r.grad == nullptr) throw Error(Exit::usage, "{}: tensor '{}' is not a parameter, it has no gradient", architecture(), key);
  return {r.grad, r.numel()};
}

void Network::zero_grad() {
  for (const auto& r : refs())
    if (r.grad != nullptr) std::fill(r.grad, r.grad + r.numel(), 0.0f);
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
