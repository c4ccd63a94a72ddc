#include "myoflow/adapt/extracted.hpp"

#include <algorithm>
#include <charconv>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::adapt {

Extracted read_extracted(const std::string& dir, const std::string& set) {
  const auto values = runtime::read_npy(dir + "/" + set + ".npy");
  const auto labels = runtime::read_npy(dir + "/labels.npy");
  const auto windows = runtime::read_npy(dir + "/windows.npy");
  const std::size_t n = values.shape.empty() ? 0 : values.shape[0];
  if (n == 0 || labels.size() != n || windows.size() != 4 * n)
    throw Error(Exit::data, "{}: {} windows of {}, {} labels and {} window rows", dir, n, set, labels.size(),
                windows.size() / 4);
  Extracted e;
  e.shape.assign(values.shape.begin() + 1, values.shape.end());
  e.data.example_size = values.size() / n;
  e.data.x.assign(values.values.begin(), values.values.end());
  for (std::size_t i = 0; i < n; ++i) {
    e.data.y.push_back(static_cast<std::int32_t>(labels.values[i]));
    e.data.recording.push_back(static_cast<std::int32_t>(windows.values[4 * i + 1]));
  }
  return e;
}

std::vector<std::int32_t> class_indices(std::span<const std::int32_t> labels, std::span<const std::int32_t> classes) {
  std::vector<std::int32_t> out(labels.size(), -1);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const auto it = std::find(classes.begin(), classes.end(), labels[i]);
    if (labels[i] >= 0 && it != classes.end()) out[i] = static_cast<std::int32_t>(it - classes.begin());
  }
  return out;
}

std::vector<std::int32_t> class_ids(const model::ModelMeta& meta) {
  std::vector<std::int32_t> ids;
  for (const auto& name : meta.class_names) {
    std::int32_t v = 0;
    const auto [p, ec] = std::from_chars(name.data(), name.data() + name.size(), v);
    if (ec != std::errc() || p != name.data() + name.size()) {
      ids.clear();
      for (std::size_t i = 0; i < meta.class_names.size(); ++i) ids.push_back(static_cast<std::int32_t>(i));
      return ids;
    }
    ids.push_back(v);
  }
  return ids;
}

}  // namespace myoflow::adapt
