#include "myoflow/adapt/train.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "loop.hpp"
#include "myoflow/model/model_file.hpp"
#include "myoflow/model/adam.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/text.hpp"

namespace myoflow::adapt {

double default_lr(const std::string& architecture) { return architecture == "tsd-dnn" ? 0.002515 : 0.001316; }

Evaluation evaluate(model::Network& net, const Dataset& d) {
  Evaluation ev;
  ev.n = d.size();
  if (d.size() == 0) return ev;
  const std::vector<float> p = detail::probabilities(net, d);
  const std::size_t k = net.n_classes();
  ev.confusion.assign(k * k, 0);
  double loss = 0;
  std::size_t right = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const float* row = p.data() + i * k;
    const auto label = static_cast<std::size_t>(d.y[i]);
    // Softmax in float may round a tiny probability to 0; clamp as a log-softmax would not.
    loss -= std::log(std::max(static_cast<double>(row[label]), 1e-30));
    const auto predicted = static_cast<std::size_t>(std::max_element(row, row + k) - row);
    if (predicted == label) ++right;
    ++ev.confusion[label * k + predicted];
  }
  ev.loss = loss / static_cast<double>(d.size());
  ev.accuracy = static_cast<double>(right) / static_cast<double>(d.size());
  return ev;
}

FitResult train_supervised(model::Network& net, const Dataset& labelled, const FitConfig& cfg) {
  check(labelled, net.n_classes(), "supervised training data");
  const detail::Split split = detail::split_for_stopping(labelled, cfg, "supervised training split");
  const Dataset& train = split.train;
  model::Adam adam = detail::make_adam(net, cfg, cfg.batch);
  detail::Batches batches(train, &train.y, cfg.batch);
  detail::Epoch epoch;
  epoch.train = [&](std::mt19937_64& rng) {
    batches.shuffle(rng);
    double total = 0;
    for (std::size_t b = 0; b < batches.count(); ++b) {
      batches.gather(b);
      adam.zero_grad();
      net.forward(batches.x(), batches.size(), model::Mode::train);
      total += net.backward(batches.y(), {}, 0.0);
      adam.step();
    }
    return total / static_cast<double>(std::max<std::size_t>(batches.count(), 1));
  };
  epoch.validate = [&] { return evaluate(net, split.stopping()); };
  return detail::run_epochs(net, adam, cfg, "supervised", epoch);
}

}  // namespace myoflow::adapt

namespace myoflow::adapt {

void save_optimizer(const std::string& model_path, const model::AdamState& s) {
  model::ModelFile f;
  f.meta.architecture = "adam-state";
  f.meta.class_names = {"none"};  // the container asks for one; a state has no classes
  f.meta.extra = {{"lr", fmt::format("{:.17g}", s.lr)}, {"step", std::to_string(s.step)}};
  f.meta.created_utc = runtime::utc_now_iso8601();
  f.tensors.push_back({"m", {static_cast<std::uint32_t>(s.m.size())}, s.m});
  f.tensors.push_back({"v", {static_cast<std::uint32_t>(s.v.size())}, s.v});
  model::save(f, model_path + ".adam");
}

std::shared_ptr<const model::AdamState> load_optimizer(const std::string& model_path) {
  const std::string path = model_path + ".adam";
  if (!std::filesystem::exists(path)) return nullptr;
  const model::ModelFile f = model::load(path);
  const std::string* lr = f.meta.find_extra("lr");
  const std::string* step = f.meta.find_extra("step");
  const model::NamedTensor* m = f.find("m");
  const model::NamedTensor* v = f.find("v");
  if (f.meta.architecture != "adam-state" || lr == nullptr || step == nullptr || m == nullptr || v == nullptr)
    throw Error(Exit::data, "{}: not an optimiser state (architecture '{}'); delete it to start a fresh optimiser", path,
                f.meta.architecture);
  auto s = std::make_shared<model::AdamState>();
  s->lr = std::stod(*lr);
  s->step = std::stoll(*step);
  s->m = m->values;
  s->v = v->values;
  return s;
}

}  // namespace myoflow::adapt
