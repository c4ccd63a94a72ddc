#include "myoflow/model/state_dict.hpp"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::model {

void import_state_dict(Network& net, const std::string& folder, StateSubset subset) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw Error(Exit::data, "import into {}: '{}' is not a folder", net.architecture(), folder);

  std::set<std::string> wanted;
  if (subset != StateSubset::buffers)
    for (auto& k : net.parameter_names()) wanted.insert(k);
  if (subset != StateSubset::parameters)
    for (auto& k : net.buffer_names()) wanted.insert(k);

  std::vector<std::string> problems;
  std::map<std::string, std::pair<std::string, runtime::NpyArray>> loaded;  // canonical key -> (file key, array)
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && e.path().extension() == ".npy") files.push_back(e.path());
  std::sort(files.begin(), files.end());

  for (const auto& path : files) {
    const std::string file_key = path.filename().string().substr(0, path.filename().string().size() - 4);
    const std::string key = net.canonical_name(file_key);
    if (!net.contains(key)) {
      problems.push_back(fmt::format("'{}' is not a tensor of this network", file_key));
      continue;
    }
    if (wanted.count(key) == 0) {
      problems.push_back(fmt::format("'{}' is a {} and does not belong in this import", file_key,
                                     net.kind(key) == TensorKind::parameter ? "parameter" : "buffer"));
      continue;
    }
    runtime::NpyArray a = runtime::read_npy(path.string());
    const Shape shape(a.shape.begin(), a.shape.end());
    if (std::string why = net.refusal(key, shape, a.values); !why.empty()) {
      problems.push_back(fmt::format("{}.npy: {}", file_key, why));
      continue;
    }
    if (auto it = loaded.find(key); it != loaded.end()) {
      if (it->second.second.values != a.values)
        problems.push_back(fmt::format("'{}' and '{}' name the same tensor but hold different values",
                                       it->second.first, file_key));
      continue;
    }
    loaded.emplace(key, std::make_pair(file_key, std::move(a)));
  }
  std::vector<std::string> missing;
  for (const auto& k : wanted)
    if (loaded.count(k) == 0) missing.push_back(k);
  if (!missing.empty())
    problems.insert(problems.begin(), fmt::format("missing {} tensor(s): {}", missing.size(), fmt::join(missing, ", ")));
  if (!problems.empty())
    throw Error(Exit::data, "import of '{}' into {} refused, nothing loaded: {}", folder, net.architecture(),
                fmt::join(problems, "; "));

  for (const auto& [key, entry] : loaded) {
    const auto& a = entry.second;
    net.set(key, Shape(a.shape.begin(), a.shape.end()), a.values);
  }
}

}  // namespace myoflow::model
