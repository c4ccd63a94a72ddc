#include "myoflow/model/stream_fit.hpp"

#include <cmath>

#include <fmt/format.h>

namespace myoflow::model {

std::string stream_mismatch(const ModelMeta& meta, double rate_hz, std::uint32_t window_samples) {
  if (!(rate_hz > 0.0 && std::isfinite(rate_hz)))
    return fmt::format("the frames give a sample rate of {} Hz, which is not a rate", rate_hz);
  if (meta.sample_rate_hz > 0.0 && rate_hz != meta.sample_rate_hz)
    return fmt::format("the frames were cut at {} Hz, the model was made for {} Hz", rate_hz, meta.sample_rate_hz);
  if (meta.window_ms > 0.0) {
    const double expected = std::round(meta.window_ms * rate_hz / 1000.0);
    if (static_cast<double>(window_samples) != expected)
      return fmt::format("the frames' windows are {} samples, the model was made for {} ms windows ({} samples at {} Hz)",
                         window_samples, meta.window_ms, expected, rate_hz);
  }
  return {};
}

}  // namespace myoflow::model
