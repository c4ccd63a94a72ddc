#pragma once
// What the adapt stage checks of the live messages it keeps for training, before they reach its
// session store: a window with a NaN/Inf value would train the candidate on NaN, and a span with
// a class outside the model's or a reversed range would label the wrong windows. Refused ones are
// counted on their input and the first of each is logged (docs/reliability.md, "Bad input").
// Plain functions, no allocation unless a problem is described; thread-safe.

#include <cstddef>
#include <cstdint>
#include <string>

namespace myoflow::adapt {

/// Whether all n values are finite.
bool finite_window(const float* values, std::size_t n) noexcept;

/// "" if a LabelSpan (first_window..last_window, gesture, kind: msg::SPAN_*) can label windows of
/// a model of n_classes classes, else why not. A dropped span's gesture is not used, so any.
std::string span_problem(std::uint64_t first_window, std::uint64_t last_window, std::int32_t gesture,
                         std::uint32_t kind, std::size_t n_classes);

}  // namespace myoflow::adapt
