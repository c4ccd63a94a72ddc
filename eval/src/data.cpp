#include "myoflow/eval/data.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include <Eigen/Core>

#include "myoflow/eval/extract.hpp"
#include "myoflow/adapt/extracted.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/lda.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::eval {

namespace {
void finish(LoadedData& out, const std::vector<std::int32_t>& classes, const std::string& what) {
  out.data.example_size = 1;
  for (auto d : out.shape) out.data.example_size *= d;
  std::vector<std::int32_t> ids = classes;
  if (ids.empty()) {
    const std::set<std::int32_t> found(out.labels.begin(), out.labels.end());
    for (auto v : found)
      if (v >= 0) ids.push_back(v);
  }
  out.data.y = adapt::class_indices(out.labels, ids);
  adapt::check(static_cast<const adapt::Examples&>(out.data), what.c_str());
}
}  // namespace

std::vector<LoadedData> load_sets(const DataSpec& spec, const std::vector<std::string>& sets,
                                  const std::vector<std::int32_t>& classes) {
  std::vector<LoadedData> out(sets.size());
  if (std::filesystem::is_directory(spec.source)) {
    for (std::size_t s = 0; s < sets.size(); ++s) {
      adapt::Extracted e = adapt::read_extracted(spec.source, sets[s]);
      out[s].shape = std::move(e.shape);
      out[s].data.x = std::move(e.data.x);
      out[s].labels = std::move(e.data.y);
      out[s].data.recording = std::move(e.data.recording);
      out[s].description = spec.source;
      finish(out[s], classes, spec.source);
    }
    return out;
  }
  ExtractOptions o;
  o.source = spec.source;
  o.sets = sets;
  o.options = spec.options;
  o.filter = spec.filter;
  o.window_ms = spec.window_ms;
  o.hop_ms = spec.hop_ms;
  Extracted e = extract(o);
  for (std::size_t s = 0; s < sets.size(); ++s) {
    out[s].shape = e.shapes.at(s);
    out[s].data.x = std::move(e.values.at(s));
    out[s].labels = e.labels;
    for (std::size_t i = 0; i < e.labels.size(); ++i) out[s].data.recording.push_back(e.windows[4 * i + 1]);
    out[s].n_channels = e.n_channels;
    out[s].sample_rate_hz = e.sample_rate_hz;
    out[s].description = e.description;
    finish(out[s], classes, spec.source);
  }
  return out;
}

LoadedData load_data(const DataSpec& spec, const std::vector<std::int32_t>& classes) {
  return std::move(load_sets(spec, {spec.features}, classes).at(0));
}

adapt::Dataset with_classes(const LoadedData& d, const std::vector<std::int32_t>& classes, const char* what) {
  adapt::Dataset all;
  all.example_size = d.data.example_size;
  all.x = d.data.x;
  all.recording = d.data.recording;
  all.y = adapt::class_indices(d.labels, classes);
  return labelled_only(all, what);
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
      X(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = static_cast<double>(e.example(i)[j]);
  return X;
}

double lda_accuracy(const adapt::Dataset& train, const adapt::Dataset& test, std::size_t classes) {
  const auto lda = model::Lda::fit(as_matrix(train), train.y, classes);
  const std::vector<std::int32_t> pred = lda.predict(as_matrix(test));
  std::size_t right = 0;
  for (std::size_t i = 0; i < pred.size(); ++i) right += pred[i] == test.y[i] ? 1 : 0;
  return test.size() > 0 ? static_cast<double>(right) / static_cast<double>(test.size()) : 0.0;
}

}  // namespace myoflow::eval
