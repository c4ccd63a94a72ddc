#include "myoflow/features/pipeline.hpp"

#include "myoflow/runtime/text.hpp"

#include <cmath>
#include <limits>

#include <fmt/ranges.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::features {
namespace {

std::uint32_t samples_of(double ms, double rate_hz, const char* what) {
  const double n = ms * rate_hz / 1000.0;
  const double rounded = std::round(n);
  if (std::abs(n - rounded) > 1e-9 || rounded < 1)
    throw Error(Exit::usage, "{} of {} ms is not a whole number of samples at {} Hz ({} samples)", what, ms, rate_hz, n);
  return static_cast<std::uint32_t>(rounded);
}

}  // namespace

FilterMode parse_filter_mode(std::string_view nick) {
  if (nick == "none") return FilterMode::none;
  if (nick == "reference") return FilterMode::reference;
  throw Error(Exit::usage, "filter mode '{}' is not one of none, reference", nick);
}

std::vector<std::string> split_list(std::string_view text, char sep) { return runtime::split_list(text, sep); }

bool fits_float32(const double* values, std::size_t n) noexcept {
  constexpr double max = static_cast<double>(std::numeric_limits<float>::max());
  for (std::size_t i = 0; i < n; ++i)
    if (!(std::abs(values[i]) <= max)) return false;  // NaN fails too
  return true;
}

FeaturePipeline::FeaturePipeline(const PipelineConfig& cfg, std::uint32_t n_channels, double sample_rate_hz,
                                 const Registry& registry)
    : windower_({samples_of(cfg.window_ms, sample_rate_hz, "a window"), samples_of(cfg.hop_ms, sample_rate_hz, "a hop"),
                 64},
                n_channels, sample_rate_hz) {
  if (cfg.sets.empty()) throw Error(Exit::usage, "no feature set named");
  const FeatureConfig fc{n_channels, windower_.config().length, sample_rate_hz};
  for (const auto& name : cfg.sets) {
    std::vector<std::string> params;
    for (const auto& o : cfg.options)
      if (o.rfind(name + ".", 0) == 0) params.push_back(o.substr(name.size() + 1));
    sets_.push_back(registry.create(name, fc, params));
    names_.push_back(name);
    ids_.push_back(feature_set_id(name));
    shapes_.push_back(sets_.back()->shape());
    out_.emplace_back(shapes_.back().size());
  }
  for (const auto& o : cfg.options) {
    bool used = false;
    for (const auto& name : cfg.sets) used = used || o.rfind(name + ".", 0) == 0;
    if (!used) throw Error(Exit::usage, "option '{}' names none of the sets in use ({})", o, fmt::join(cfg.sets, ", "));
  }
  if (cfg.filter == FilterMode::reference) {
    reference_.emplace(filter::butterworth_bandpass_ba(cfg.reference_band, sample_rate_hz), n_channels,
                       windower_.config().length);
    filtered_.assign(std::size_t{n_channels} * windower_.config().length, 0.0);
  }
}

WindowView FeaturePipeline::prepare(const WindowView& w) noexcept {
  if (!reference_) return w;
  reference_->apply(w.data, filtered_.data());
  return {filtered_.data(), w.n_channels, w.n_samples, w.sample_rate_hz};
}

}  // namespace myoflow::features
