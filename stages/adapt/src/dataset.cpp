#include "myoflow/adapt/dataset.hpp"

#include <algorithm>
#include <cmath>

#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

void check(const Examples& e, const char* what) {
  if (e.example_size == 0) throw Error(Exit::data, "{}: windows have no values (example_size 0)", what);
  if (e.x.size() != e.size() * e.example_size)
    throw Error(Exit::data, "{}: {} values for {} windows of {}", what, e.x.size(), e.size(), e.example_size);
  for (std::size_t i = 0; i < e.x.size(); ++i)
    if (!std::isfinite(e.x[i]))
      throw Error(Exit::data, "{}: window {} holds a non-finite value at position {}", what, i / e.example_size,
                  i % e.example_size);
}

void check(const Dataset& d, std::size_t classes, const char* what) {
  check(static_cast<const Examples&>(d), what);
  if (d.y.size() != d.size()) throw Error(Exit::data, "{}: {} labels for {} windows", what, d.y.size(), d.size());
  for (std::size_t i = 0; i < d.y.size(); ++i)
    if (d.y[i] < 0 || static_cast<std::size_t>(d.y[i]) >= classes)
      throw Error(Exit::data, "{}: window {} has label {}, outside [0, {}) (drop unlabeled windows first)", what, i,
                  d.y[i], classes);
}

Examples select(const Examples& e, std::span<const std::size_t> indices) {
  Examples out;
  out.example_size = e.example_size;
  out.x.reserve(indices.size() * e.example_size);
  out.recording.reserve(indices.size());
  for (auto i : indices) {
    out.x.insert(out.x.end(), e.example(i), e.example(i) + e.example_size);
    out.recording.push_back(e.recording[i]);
  }
  return out;
}

Dataset select(const Dataset& d, std::span<const std::size_t> indices) {
  Dataset out;
  static_cast<Examples&>(out) = select(static_cast<const Examples&>(d), indices);
  out.y.reserve(indices.size());
  for (auto i : indices) out.y.push_back(d.y[i]);
  return out;
}

Dataset concat(const Dataset& a, const Dataset& b) {
  if (a.size() == 0) return b;
  if (b.size() == 0) return a;
  if (a.example_size != b.example_size)
    throw Error(Exit::usage, "datasets of {} and {} values per window cannot be joined", a.example_size,
                b.example_size);
  Dataset out = a;
  out.x.insert(out.x.end(), b.x.begin(), b.x.end());
  out.recording.insert(out.recording.end(), b.recording.begin(), b.recording.end());
  out.y.insert(out.y.end(), b.y.begin(), b.y.end());
  return out;
}

Dataset kept(const Examples& e, std::span<const std::int32_t> labels) {
  if (labels.size() != e.size())
    throw Error(Exit::usage, "{} pseudo-labels for {} windows", labels.size(), e.size());
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] >= 0) idx.push_back(i);
  Dataset out;
  static_cast<Examples&>(out) = select(e, idx);
  for (auto i : idx) out.y.push_back(labels[i]);
  return out;
}

std::vector<std::size_t> recording_offsets(const Examples& e) {
  std::vector<std::size_t> out{0};
  for (std::size_t i = 1; i < e.size(); ++i)
    if (e.recording[i] != e.recording[i - 1]) out.push_back(i);
  out.push_back(e.size());  // {0, 0} for no window
  return out;
}

}  // namespace myoflow::adapt
