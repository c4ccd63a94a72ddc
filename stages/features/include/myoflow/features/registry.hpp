#pragma once
// The registry of feature sets (GStreamer's element registry, for features): a name, a
// description, declared parameters and a factory. Built-ins register themselves beside their
// definition (see builtins.cpp, which only lists them); plug-ins register through plugin.h.
//
//   auto set = features::builtin_registry().create("tsd", {10, 150, 1000.0}, {});
//   std::vector<double> out(set->shape().size());
//   set->compute(window, out.data());

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/features/feature_set.hpp"
#include "myoflow/runtime/params.hpp"

namespace myoflow::features {

using Factory = std::function<std::unique_ptr<FeatureSet>(const FeatureConfig&, const runtime::Params&)>;

struct FeatureSetInfo {
  std::string name;         // as in graph files: lower-case, e.g. "tsd", "htd", "tdpsd"
  std::string description;  // one line
  std::vector<runtime::ParamSpec> params;  // thresholds and such, with documented defaults
  Factory factory;
  std::string origin = "built-in";         // or the plug-in's path
};

class Registry {
 public:
  /// Throws Error if the name is taken or empty.
  void add(FeatureSetInfo info);
  /// Makes a set; `params` are `key=value` words checked against the set's declared parameters.
  /// Throws Error(usage) for an unknown name (listing the known ones) or parameter.
  std::unique_ptr<FeatureSet> create(std::string_view name, const FeatureConfig& cfg,
                                     const std::vector<std::string>& params = {}) const;
  const FeatureSetInfo* find(std::string_view name) const noexcept;
  const std::vector<FeatureSetInfo>& sets() const noexcept { return sets_; }

 private:
  std::vector<FeatureSetInfo> sets_;
};

/// The process-wide registry, holding every built-in set (and plug-ins once loaded).
Registry& builtin_registry();

/// Loads a plug-in shared library and registers its sets. Throws Error naming the file if it
/// cannot be loaded, lacks myoflow_register_features, or was built for another ABI.
void load_plugin(Registry& registry, const std::string& path);

}  // namespace myoflow::features
