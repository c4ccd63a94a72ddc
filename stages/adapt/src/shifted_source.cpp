// The class-matched offset of a new session (methods.hpp, shifted_source).
#include <algorithm>

#include "myoflow/adapt/methods.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

Examples shifted_source(const Dataset& source, const Examples& target, std::span<const std::int32_t> predicted,
                        std::size_t classes) {
  const std::size_t d = source.example_size;
  if (target.example_size != d)
    throw Error(Exit::usage, "shifted_source: target windows of {} values, source windows of {}", target.example_size, d);
  if (predicted.size() != target.size())
    throw Error(Exit::usage, "shifted_source: {} predicted classes for {} target windows", predicted.size(), target.size());
  if (target.size() == 0) throw Error(Exit::usage, "shifted_source: no target windows");
  // Class means of the source, in double: thousands of windows summed.
  std::vector<double> mean(classes * d, 0.0);
  std::vector<std::size_t> count(classes, 0);
  for (std::size_t i = 0; i < source.size(); ++i) {
    const auto c = static_cast<std::size_t>(source.y[i]);
    if (c >= classes) throw Error(Exit::usage, "shifted_source: source label {} is not below {}", source.y[i], classes);
    ++count[c];
    const float* x = source.example(i);
    for (std::size_t j = 0; j < d; ++j) mean[c * d + j] += static_cast<double>(x[j]);
  }
  for (std::size_t c = 0; c < classes; ++c)
    for (std::size_t j = 0; j < d && count[c] > 0; ++j) mean[c * d + j] /= static_cast<double>(count[c]);
  std::vector<double> delta(d, 0.0);
  for (std::size_t i = 0; i < target.size(); ++i) {
    const auto c = static_cast<std::size_t>(predicted[i]);
    if (predicted[i] < 0 || c >= classes || count[c] == 0)
      throw Error(Exit::usage, "shifted_source: predicted class {} of target window {} has no source window", predicted[i], i);
    const float* x = target.example(i);
    for (std::size_t j = 0; j < d; ++j) delta[j] += static_cast<double>(x[j]) - mean[c * d + j];
  }
  for (double& v : delta) v /= static_cast<double>(target.size());
  Examples out;
  out.example_size = d;
  out.recording = source.recording;
  out.x = source.x;
  for (std::size_t i = 0; i < source.size(); ++i) {
    float* x = out.x.data() + i * d;
    for (std::size_t j = 0; j < d; ++j) x[j] = static_cast<float>(static_cast<double>(x[j]) + delta[j]);
  }
  return out;
}

std::vector<std::int32_t> predicted_classes(model::Network& net, const Examples& windows) {
  const std::size_t k = net.n_classes();
  std::vector<float> p(windows.size() * k);
  net.predict(windows.x.data(), windows.size(), p.data());
  std::vector<std::int32_t> out(windows.size());
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const float* row = p.data() + i * k;
    out[i] = static_cast<std::int32_t>(std::max_element(row, row + k) - row);
  }
  return out;
}

}  // namespace myoflow::adapt
