// `myoflow features list` and `myoflow features check`: what feature sets exist, and the
// conformance check a plug-in author (or a built-in's maintainer) runs against reference arrays.

#include <cmath>

#include "commands.hpp"
#include "myoflow/features/registry.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::tool {

namespace {
void load(const std::vector<std::string>& plugins) {
  for (const auto& p : plugins) features::load_plugin(features::builtin_registry(), p);
}
}  // namespace

int run_features_list(const std::vector<std::string>& plugins) {
  load(plugins);
  for (const auto& s : features::builtin_registry().sets()) {
    const auto set = s.factory({10, 150, 1000.0}, runtime::Params::parse(s.params, {}));
    const auto shape = set->shape();
    std::string dims;
    for (std::uint32_t i = 0; i < shape.n_dims; ++i) dims += fmt::format("{}{}", i ? " x " : "", shape.dims[i]);
    fmt::print("{:<14} {:<16} {}{}\n", s.name, dims, s.description, s.origin == "built-in" ? "" : " [" + s.origin + "]");
    for (const auto& p : s.params) fmt::print("{:<14}   {}={}  {}\n", "", p.key, p.default_value, p.description);
  }
  fmt::print("(shapes for 10 channels x 150 samples at 1000 Hz)\n");
  return 0;
}

int run_features_check(const FeaturesCheckOptions& o) {
  load(o.plugins);
  const auto windows = runtime::read_npy(o.windows);
  const auto expected = runtime::read_npy(o.expected);
  if (windows.shape.size() != 3)
    throw Error(Exit::data, "{}: expected windows of shape (windows, channels, samples), got {} dimensions", o.windows,
                windows.shape.size());
  const auto n = windows.shape[0];
  const auto channels = static_cast<std::uint32_t>(windows.shape[1]);
  const auto samples = static_cast<std::uint32_t>(windows.shape[2]);
  auto set = features::builtin_registry().create(o.set, {channels, samples, o.rate_hz}, o.options);
  const std::size_t per = set->shape().size();
  if (expected.shape.empty() || expected.shape[0] != n || expected.size() != n * per)
    throw Error(Exit::data, "{}: expected {} windows x {} values of '{}', the file holds {} values", o.expected, n, per,
                o.set, expected.size());
  std::vector<double> out(per);
  double worst = 0;
  std::size_t worst_at = 0, failures = 0, undefined = 0;
  for (std::size_t w = 0; w < n; ++w) {
    const features::WindowView v{windows.values.data() + w * channels * samples, channels, samples, o.rate_hz};
    undefined += set->compute(v, out.data());
    for (std::size_t i = 0; i < per; ++i) {
      const double e = expected.values[w * per + i];
      const double err = std::abs(out[i] - e);
      const double allowed = o.atol + o.rtol * std::abs(e);
      if (!(err <= allowed)) ++failures;
      const double rel = err / std::max(allowed, 1e-300);
      if (rel > worst) {
        worst = rel;
        worst_at = w * per + i;
      }
    }
  }
  fmt::print("{}: {} windows x {} values, {} outside |err| <= {} + {}*|expected|, {} undefined; worst at value {} "
             "(window {}, index {}): {:.3g} of the allowed error\n",
             o.set, n, per, failures, o.atol, o.rtol, undefined, worst_at, worst_at / per, worst_at % per, worst);
  return failures == 0 ? 0 : 1;
}

}  // namespace myoflow::tool
