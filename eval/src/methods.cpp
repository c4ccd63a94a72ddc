#include "myoflow/eval/methods.hpp"

#include <fmt/format.h>

#include "myoflow/adapt/registry.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::eval {

const std::vector<std::string>& method_names() {
  // The two references first, then every adaptation method of the registry in its order.
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v = {"none", "recalibration"};
    for (const adapt::Method& m : adapt::methods()) v.emplace_back(m.name);
    return v;
  }();
  return names;
}

std::vector<std::int32_t> run_method(const std::string& m, model::Network& net, const MethodInputs& in) {
  if (m == "none") return {};
  if (m == "recalibration") {
    if (in.target_labelled == nullptr) throw Error(Exit::software, "recalibration needs the target's labels");
    adapt::FitConfig f = adapt::fit_config(in.batch);
    f.seed = in.seed;
    if (in.max_epochs > 0) f.max_epochs = in.max_epochs;
    f.resume = in.optimizer;
    adapt::train_supervised(net, *in.target_labelled, f);
    return {};
  }
  const adapt::Method& method = adapt::find_method(m);
  adapt::MethodInputs a;
  a.source = in.source;
  a.target = in.target;
  a.replay = in.replay;
  a.resume = in.optimizer;
  a.fit.batch = in.batch;
  a.fit.seed = in.seed;
  a.fit.max_epochs = in.max_epochs;
  a.scope = in.per_recording ? adapt::Scope::recording : adapt::Scope::session;
  a.hop_s = in.hop_s;
  a.window_s = in.window_s;
  adapt::MethodResult r = method.run(net, a);
  log::debug("{}: {}", m, r.summary);
  if (in.replay != nullptr && m.starts_with("scadann")) in.replay->push_back(std::move(r.pseudo_labelled));
  return r.pseudo_labels;
}

}  // namespace myoflow::eval
