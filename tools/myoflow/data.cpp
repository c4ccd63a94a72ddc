#include "data.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include <Eigen/Core>

#include "commands.hpp"
#include "myoflow/adapt/extracted.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/lda.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::tool {

LoadedData load_data(const DataSpec& spec, const std::vector<std::int32_t>& classes) {
  LoadedData out;
  std::vector<float> x;
  if (std::filesystem::is_directory(spec.source)) {
    adapt::Extracted e = adapt::read_extracted(spec.source, spec.features);
    out.shape = std::move(e.shape);
    x = std::move(e.data.x);
    out.labels = std::move(e.data.y);
    out.data.recording = std::move(e.data.recording);
    out.description = spec.source;
  } else {
    ExtractOptions o;
    o.source = spec.source;
    o.sets = {spec.features};
    o.options = spec.options;
    o.filter = spec.filter;
    o.window_ms = spec.window_ms;
    o.hop_ms = spec.hop_ms;
    Extracted e = extract(o);
    out.shape = e.shapes.at(0);
    x = std::move(e.values.at(0));
    out.labels = std::move(e.labels);
    for (std::size_t i = 0; i < out.labels.size(); ++i) out.data.recording.push_back(e.windows[4 * i + 1]);
    out.n_channels = e.n_channels;
    out.sample_rate_hz = e.sample_rate_hz;
    out.description = e.description;
  }
  out.data.example_size = 1;
  for (auto d : out.shape) out.data.example_size *= d;
  out.data.x = std::move(x);
  std::vector<std::int32_t> ids = classes;
  if (ids.empty()) {
    const std::set<std::int32_t> found(out.labels.begin(), out.labels.end());
    for (auto v : found)
      if (v >= 0) ids.push_back(v);
  }
  out.data.y = adapt::class_indices(out.labels, ids);
  adapt::check(static_cast<const adapt::Examples&>(out.data), spec.source.c_str());
  return out;
}

DataSpec spec_from_model(const model::ModelMeta& meta, const std::string& source) {
  DataSpec s;
  s.source = source;
  s.features = meta.feature_set;
  for (const auto& [k, v] : meta.feature_params) s.options.push_back(meta.feature_set + "." + k + "=" + v);
  s.filter = meta.filter_mode;
  s.window_ms = meta.window_ms;
  s.hop_ms = meta.hop_ms;
  return s;
}

adapt::Dataset labelled_only(const adapt::Dataset& d, const char* what) {
  adapt::Dataset out = adapt::kept(d, d.y);
  if (out.size() == 0) throw Error(Exit::data, "{}: no window has a label that is one of the classes", what);
  return out;
}

std::unique_ptr<model::Network> make_network(const std::string& arch, const std::vector<std::size_t>& shape,
                                             std::size_t classes, std::uint64_t seed) {
  if (arch == "tsd-dnn") {
    if (shape.size() != 1)
      throw Error(Exit::usage, "tsd-dnn reads a feature vector; this feature set gives windows of {} dimensions",
                  shape.size());
    model::TsdDnnConfig c;
    c.n_classes = classes;
    c.n_inputs = shape[0];
    c.seed = seed;
    return std::make_unique<model::TsdDnn>(c);
  }
  if (arch == "convnet") {
    if (shape.size() != 3)
      throw Error(Exit::usage, "convnet reads (frames, electrodes, bins) spectrograms; use --features spectrogram");
    model::ConvNetConfig c;
    c.n_classes = classes;
    c.in_channels = shape[0];
    c.in_height = shape[1];
    c.in_width = shape[2];
    c.seed = seed;
    return std::make_unique<model::SpectrogramConvNet>(c);
  }
  throw Error(Exit::usage, "--arch {} is not one of convnet, tsd-dnn, lda", arch);
}

Eigen::MatrixXd as_matrix(const adapt::Examples& e) {
  Eigen::MatrixXd X(static_cast<Eigen::Index>(e.size()), static_cast<Eigen::Index>(e.example_size));
  for (std::size_t i = 0; i < e.size(); ++i)
    for (std::size_t j = 0; j < e.example_size; ++j)
      X(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = e.example(i)[j];
  return X;
}

double lda_accuracy(const adapt::Dataset& train, const adapt::Dataset& test, std::size_t classes) {
  const auto lda = model::Lda::fit(as_matrix(train), train.y, classes);
  const std::vector<std::int32_t> pred = lda.predict(as_matrix(test));
  std::size_t right = 0;
  for (std::size_t i = 0; i < pred.size(); ++i) right += pred[i] == test.y[i] ? 1 : 0;
  return test.size() > 0 ? static_cast<double>(right) / static_cast<double>(test.size()) : 0.0;
}

}  // namespace myoflow::tool
