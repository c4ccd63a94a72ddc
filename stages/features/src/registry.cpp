#include "myoflow/features/registry.hpp"

#include <dlfcn.h>

#include <cmath>

#include "myoflow/features/plugin.h"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::features {

void Registry::add(FeatureSetInfo info) {
  if (info.name.empty()) throw Error(Exit::software, "a feature set needs a name");
  if (const auto* existing = find(info.name))
    throw Error(Exit::config, "feature set '{}' from {} is already registered (from {})", info.name, info.origin,
                existing->origin);
  sets_.push_back(std::move(info));
}

const FeatureSetInfo* Registry::find(std::string_view name) const noexcept {
  for (const auto& s : sets_)
    if (s.name == name) return &s;
  return nullptr;
}

std::unique_ptr<FeatureSet> Registry::create(std::string_view name, const FeatureConfig& cfg,
                                             const std::vector<std::string>& params) const {
  const FeatureSetInfo* info = find(name);
  if (info == nullptr) {
    std::string known;
    for (const auto& s : sets_) known += (known.empty() ? "" : ", ") + s.name;
    throw Error(Exit::usage, "unknown feature set '{}'; known sets: {}", name, known);
  }
  if (cfg.n_channels < 1 || cfg.n_samples < 2 || !(cfg.sample_rate_hz > 0))
    throw Error(Exit::usage, "feature set '{}': windows of {} channels x {} samples at {} Hz are not possible", name,
                cfg.n_channels, cfg.n_samples, cfg.sample_rate_hz);
  auto set = info->factory(cfg, runtime::Params::parse(info->params, params));
  if (set->shape().size() == 0 || set->shape().n_dims < 1 || set->shape().n_dims > 3)
    throw Error(Exit::software, "feature set '{}' reports an empty or invalid shape", name);
  return set;
}

// ---- plug-ins ------------------------------------------------------------------------------

namespace {

// A plug-in's feature behind the FeatureSet interface.
class PluginSet final : public FeatureSet {
 public:
  PluginSet(const myoflow_feature& f, const FeatureConfig& cfg) : f_(f), cfg_(cfg) {
    std::uint32_t dims[3] = {1, 1, 1};
    const int n = f_.shape(cfg.n_channels, cfg.n_samples, cfg.sample_rate_hz, dims);
    if (n < 1 || n > 3)
      throw Error(Exit::usage, "plug-in feature '{}' does not support windows of {} channels x {} samples at {} Hz",
                  f_.name, cfg.n_channels, cfg.n_samples, cfg.sample_rate_hz);
    shape_.n_dims = static_cast<std::uint32_t>(n);
    for (int i = 0; i < 3; ++i) shape_.dims[static_cast<std::size_t>(i)] = i < n ? dims[i] : 1;
  }
  Shape shape() const noexcept override { return shape_; }
  std::uint32_t compute(const WindowView& w, double* out) noexcept override {
    const std::uint32_t n = shape_.size();
    const int got = f_.compute(w.data, w.n_channels, w.n_samples, w.sample_rate_hz, out, n);
    std::uint32_t undefined = 0;
    // A plug-in that fails or writes less, or writes NaN/Inf, must not pass that downstream.
    for (std::uint32_t i = 0; i < n; ++i)
      if (got < 0 || static_cast<std::uint32_t>(got) <= i || !std::isfinite(out[i])) {
        out[i] = 0.0;
        ++undefined;
      }
    return undefined;
  }

 private:
  myoflow_feature f_;
  FeatureConfig cfg_;
  Shape shape_;
};

struct Host {
  Registry* registry;
  std::string path;
};

int host_add(myoflow_registry* self, const myoflow_feature* f) {
  auto* host = static_cast<Host*>(self->host);
  if (f == nullptr || f->name == nullptr || f->shape == nullptr || f->compute == nullptr) return -1;
  if (f->abi != MYOFLOW_FEATURE_ABI) {
    log::error("{}: feature '{}' was built for plug-in ABI {}, this myoflow has ABI {}: rebuild it", host->path,
               f->name, f->abi, MYOFLOW_FEATURE_ABI);
    return -2;
  }
  try {
    const myoflow_feature copy = *f;
    host->registry->add({f->name, f->description ? f->description : "", {},
                         [copy](const FeatureConfig& cfg, const runtime::Params&) {
                           return std::make_unique<PluginSet>(copy, cfg);
                         },
                         host->path});
  } catch (const Error& e) {
    log::error("{}", e.what());
    return -3;
  }
  return 0;
}

}  // namespace

void load_plugin(Registry& registry, const std::string& path) {
  // RTLD_NODELETE: the registered function pointers stay valid for the process's life.
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
  if (lib == nullptr) throw Error(Exit::config, "cannot load feature plug-in {}: {}", path, dlerror());
  auto* reg = reinterpret_cast<int (*)(myoflow_registry*)>(dlsym(lib, "myoflow_register_features"));
  if (reg == nullptr) {
    dlclose(lib);
    throw Error(Exit::config, "{} is not a myoflow feature plug-in: it exports no myoflow_register_features", path);
  }
  Host host{&registry, path};
  myoflow_registry r{MYOFLOW_FEATURE_ABI, &host, host_add};
  const std::size_t before = registry.sets().size();
  if (const int rc = reg(&r); rc != 0)
    throw Error(Exit::config, "feature plug-in {} failed to register (returned {}); see the log above", path, rc);
  log::info("loaded {} feature set(s) from {}", registry.sets().size() - before, path);
}

}  // namespace myoflow::features
