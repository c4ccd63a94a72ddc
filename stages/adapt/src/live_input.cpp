#include "myoflow/adapt/live_input.hpp"

#include <cmath>

#include <fmt/format.h>

#include "myoflow/schemas.hpp"

namespace myoflow::adapt {

bool finite_window(const float* values, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

std::string span_problem(std::uint64_t first_window, std::uint64_t last_window, std::int32_t gesture,
                         std::uint32_t kind, std::size_t n_classes) {
  if (kind != myoflow_msg_SPAN_KEPT && kind != myoflow_msg_SPAN_RELABELED && kind != myoflow_msg_SPAN_DROPPED)
    return fmt::format("span of windows {}..{}: kind {} is not kept (0), relabeled (1) or dropped (2)", first_window,
                       last_window, kind);
  if (last_window < first_window)
    return fmt::format("span of windows {}..{}: the last window is before the first", first_window, last_window);
  if (kind != myoflow_msg_SPAN_DROPPED && (gesture < 0 || static_cast<std::size_t>(gesture) >= n_classes))
    return fmt::format("span of windows {}..{}: class {} is not one of the model's {} classes", first_window, last_window,
                       gesture, n_classes);
  return {};
}

}  // namespace myoflow::adapt
