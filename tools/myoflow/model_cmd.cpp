// `myoflow model info|import|fit-lda` and `myoflow predict`: model files from the command line.

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <sstream>

#include "commands.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/update.hpp"
#include "myoflow/model/convnet.hpp"
#include "myoflow/model/lda.hpp"
#include "myoflow/model/state_dict.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/trace.hpp"
#include "myoflow/runtime/transport.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/text.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::tool {

namespace {

std::vector<std::string> numbered_classes(std::size_t k) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < k; ++i) names.push_back(std::to_string(i));
  return names;
}

model::ModelMeta meta_from(const ModelCommonOptions& o, std::size_t n_classes) {
  model::ModelMeta m;
  m.class_names = o.class_names.empty() ? numbered_classes(n_classes) : o.class_names;
  if (m.class_names.size() != n_classes)
    throw Error(Exit::usage, "{} class names given for {} classes", m.class_names.size(), n_classes);
  m.feature_set = o.feature_set;
  m.filter_mode = o.filter;
  m.window_ms = o.window_ms;
  m.hop_ms = o.hop_ms;
  m.n_channels = o.n_channels;
  m.sample_rate_hz = o.sample_rate_hz;
  m.training_data = o.training_data;
  m.created_utc = runtime::utc_now_iso8601();
  m.model_version = o.version;
  return m;
}

}  // namespace

int run_model_info(const std::string& path) {
  const auto f = model::load(path);
  const auto& m = f.meta;
  fmt::print("{}\n  architecture   {}\n  model version  {}\n  classes        {} ({})\n  features       {} ({} filter, "
             "{} ms windows every {} ms, {} channels at {} Hz)\n  trained on     {}\n  created        {}\n",
             path, m.architecture, m.model_version, m.n_classes(), fmt::join(m.class_names, ", "), m.feature_set,
             m.filter_mode, m.window_ms, m.hop_ms, m.n_channels, m.sample_rate_hz, m.training_data, m.created_utc);
  for (const auto& [k, v] : m.feature_params) fmt::print("  feature param  {}={}\n", k, v);
  if (m.architecture == "lda") {
    fmt::print("  values         {} in {} tensors\n", f.parameter_count(), f.tensors.size());
  } else {
    const auto net = model::network_from_model_file(f);
    fmt::print("  parameters     {} trainable ({} values in {} tensors with the batch-norm buffers)\n",
               net->parameter_count(), f.parameter_count(), f.tensors.size());
  }
  for (const auto& [k, v] : m.extra) fmt::print("  {:<14} {}\n", k, v);
  return 0;
}

int run_model_import(const ModelImportOptions& o) {
  std::unique_ptr<model::Network> net;
  if (o.architecture == "tsd-dnn") {
    model::TsdDnnConfig c;
    c.n_classes = o.n_classes;
    c.n_inputs = o.n_inputs;
    net = std::make_unique<model::TsdDnn>(c);
  } else if (o.architecture == "spectrogram-convnet") {
    model::ConvNetConfig c;
    c.n_classes = o.n_classes;
    net = std::make_unique<model::SpectrogramConvNet>(c);
  } else {
    throw Error(Exit::usage, "--architecture {} is not one of tsd-dnn, spectrogram-convnet", o.architecture);
  }
  model::import_state_dict(*net, o.state_dict);
  const auto file = model::to_model_file(*net, meta_from(o.common, o.n_classes));
  model::save(file, o.out);
  fmt::print("imported {} ({} trainable parameters) from {} into {}\n", o.architecture, net->parameter_count(),
             o.state_dict, o.out);
  return 0;
}

int run_fit_lda(const FitLdaOptions& o) {
  const auto x = runtime::read_npy(o.features);
  const auto y = runtime::read_npy(o.labels);
  if (x.shape.empty() || y.shape.size() != 1 || y.shape[0] != x.shape[0])
    throw Error(Exit::data, "{} holds {} rows but {} holds {} labels", o.features, x.shape.empty() ? 0 : x.shape[0],
                o.labels, y.size());
  const std::size_t n = x.shape[0], d = x.size() / std::max<std::size_t>(n, 1);
  Eigen::MatrixXd X(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(d));
  std::vector<std::int32_t> labels;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < d; ++j) X(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = x.values[i * d + j];
    labels.push_back(static_cast<std::int32_t>(y.values[i]));
  }
  const auto lda = model::Lda::fit(X, labels);
  const auto file = lda.to_model_file(meta_from(o.common, lda.n_classes()));
  model::save(file, o.out);
  fmt::print("fitted LDA on {} windows x {} features ({} classes) into {}\n", n, d, lda.n_classes(), o.out);
  return 0;
}

int run_predict(const PredictOptions& o) {
  auto c = model::make_classifier(model::load(o.model));
  const auto x = runtime::read_npy(o.features);
  const std::size_t n = x.shape.empty() ? 0 : x.shape[0];
  if (n == 0 || x.size() != n * c->n_inputs())
    throw Error(Exit::data, "{}: {} windows x {} values, but the model reads {} values per window", o.features, n,
                n == 0 ? 0 : x.size() / n, c->n_inputs());
  std::vector<float> in(x.values.begin(), x.values.end()), probs(n * c->n_classes());
  const std::int64_t t0 = runtime::now_ns();
  c->classify_batch(in.data(), n, probs.data());
  const double s = static_cast<double>(runtime::now_ns() - t0) / 1e9;
  runtime::write_npy(o.out, {n, c->n_classes()}, probs.data());
  std::string accuracy;
  if (!o.labels.empty()) {
    const auto y = runtime::read_npy(o.labels);
    if (y.size() != n) throw Error(Exit::data, "{} holds {} labels for {} windows", o.labels, y.size(), n);
    std::size_t right = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const float* p = &probs[i * c->n_classes()];
      const auto g = static_cast<double>(std::max_element(p, p + c->n_classes()) - p);
      right += (g == y.values[i]) ? 1 : 0;
    }
    accuracy = fmt::format(", accuracy {:.2f} % against {}", 100.0 * static_cast<double>(right) / static_cast<double>(n), o.labels);
  }
  fmt::print("{} windows in {:.3f} s ({:.0f} windows/s){}; wrote {}\n", n, s, static_cast<double>(n) / s, accuracy, o.out);
  return 0;
}

}  // namespace myoflow::tool

namespace myoflow::tool {

int run_model_publish(const ModelPublishOptions& o) {
  // Parse first: only a model that loads is sent (infer checks again, as it must).
  const auto file = model::load(o.file);
  const std::string bytes = runtime::read_file(o.file);
  if (bytes.size() > sizeof(msg::ModelUpdate{}.payload))
    throw Error(Exit::data, "{} is {} bytes; a ModelUpdate carries at most {}", o.file, bytes.size(),
                sizeof(msg::ModelUpdate{}.payload));
  runtime::ensure_dds_config(runtime::DdsConfig::shm);
  runtime::Transport t({fmt::format("myoflow_publish_{}", getpid()), o.transport == "iox", 0, 10.0});
  runtime::PortConfig c;
  c.topic = o.topic;
  c.backend = runtime::parse_backend(o.transport);
  c.depth = 4;
  auto pub = t.publisher<msg::ModelUpdate>(c);
  const std::int64_t deadline = runtime::now_ns() + static_cast<std::int64_t>(o.wait_s * 1e9);
  while (!pub.has_subscribers() && runtime::now_ns() < deadline) t.wait(10'000'000);
  if (!pub.has_subscribers()) throw Error(Exit::unavailable, "no subscriber on '{}' after {} s", o.topic, o.wait_s);
  auto u = pub.loan();
  if (!u) throw Error(Exit::unavailable, "no shared-memory chunk for a ModelUpdate");
  runtime::start_trace(u->hdr, 0, runtime::now_ns(), -1, 0, runtime::now_ns());
  model::fill_update(*u, {reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}, file.meta.model_version);
  if (o.corrupt) u->payload[u->byte_length / 2] ^= 0x5a;  // for tests: the receiver must reject it
  std::move(u).publish();
  t.wait(200'000'000);  // let the transport deliver before the process (and its chunk) goes
  fmt::print("published {} v{} ({} bytes) on '{}'{}\n", file.meta.architecture, file.meta.model_version, bytes.size(),
             o.topic, o.corrupt ? " with one byte flipped" : "");
  return 0;
}

}  // namespace myoflow::tool
