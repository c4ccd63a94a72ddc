#pragma once
// Windowing plus feature sets, as one unit: what the features stage runs on its input stream
// and what `myoflow extract` runs offline, so the two give the same numbers bit for bit.
//
//   FeaturePipeline fp(cfg, n_channels, rate_hz);
//   fp.push(block, stride, n, recording, first_sample, label,
//           [](const FeatureOutput& o) { /* one call per window and set */ });
//
// In reference filter mode every window is band-passed on its own from zero state with the
// 8th-order (b, a) filter, as the authors' code did; otherwise windows are taken as they come
// (already filtered by the filter stage, or raw). Not thread-safe. Allocates only when built.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "myoflow/features/registry.hpp"
#include "myoflow/features/windower.hpp"
#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/reference_filter.hpp"

namespace myoflow::features {

enum class FilterMode { none, reference };
FilterMode parse_filter_mode(std::string_view nick);  // "none" | "reference"; throws Error(usage)

struct PipelineConfig {
  std::vector<std::string> sets = {"spectrogram"};
  /// Parameters of the sets as "<set>.<key>=<value>", e.g. "htd.ssc_threshold=100".
  std::vector<std::string> options;
  double window_ms = 150.0;
  double hop_ms = 50.0;
  FilterMode filter = FilterMode::none;
  filter::BandpassConfig reference_band;  // for FilterMode::reference
};

struct FeatureOutput {
  std::uint32_t set;           // index into FeaturePipeline::set_names()
  std::uint32_t set_id;        // feature_set_id(name)
  const Shape& shape;
  const WindowInfo& window;
  const double* values;        // shape.size() values
  std::uint32_t undefined;     // values replaced by their documented stand-in
};

/// Whether every one of n values is finite as float32, the type a FeatureFrame carries: a value
/// finite in double can still overflow it when the input was out of range.
bool fits_float32(const double* values, std::size_t n) noexcept;

class FeaturePipeline {
 public:
  /// Throws Error: unknown set or option, a window or hop that is not a whole number of samples.
  FeaturePipeline(const PipelineConfig& cfg, std::uint32_t n_channels, double sample_rate_hz,
                  const Registry& registry = builtin_registry());

  /// See Windower::push; emit(const FeatureOutput&) once per completed window and set.
  template <class Emit>
  bool push(const float* data, std::size_t stride, std::uint32_t n_samples, std::uint32_t recording_id,
            std::uint64_t first_sample, std::int32_t label, Emit&& emit) {
    return windower_.push(data, stride, n_samples, recording_id, first_sample, label,
                          [&](const WindowView& w, const WindowInfo& info) {
                            const WindowView v = prepare(w);
                            for (std::uint32_t i = 0; i < sets_.size(); ++i) {
                              const std::uint32_t undefined = sets_[i]->compute(v, out_[i].data());
                              emit(FeatureOutput{i, ids_[i], shapes_[i], info, out_[i].data(), undefined});
                            }
                          });
  }
  void reset() noexcept { windower_.reset(); }

  const std::vector<std::string>& set_names() const noexcept { return names_; }
  const Shape& shape(std::uint32_t i) const noexcept { return shapes_[i]; }
  std::uint32_t window_samples() const noexcept { return windower_.config().length; }
  std::uint32_t hop_samples() const noexcept { return windower_.config().hop; }

 private:
  WindowView prepare(const WindowView& w) noexcept;

  Windower windower_;
  std::optional<filter::ReferenceFilter> reference_;
  std::vector<double> filtered_;  // [channel][sample], reference mode
  std::vector<std::string> names_;
  std::vector<std::uint32_t> ids_;
  std::vector<std::unique_ptr<FeatureSet>> sets_;
  std::vector<Shape> shapes_;
  std::vector<std::vector<double>> out_;
};

/// "a,b,c" -> {"a", "b", "c"} (empty items dropped): how lists are written in parameters.
std::vector<std::string> split_list(std::string_view text, char sep = ',');

}  // namespace myoflow::features
