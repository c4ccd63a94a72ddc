// The user's model folder (model_store.hpp).

#include "myoflow/adapt/model_store.hpp"

#include <charconv>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "myoflow/adapt/train.hpp"
#include "myoflow/runtime/clock.hpp"

namespace myoflow::adapt {
namespace fs = std::filesystem;

ModelStore::ModelStore(std::string dir) : dir_(std::move(dir)) {
  fs::create_directories(dir_ + "/models");
  fs::create_directories(dir_ + "/rejected");
}

std::string ModelStore::newest(std::uint64_t& version) const {
  std::string best;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_ + "/models", ec)) {
    const std::string f = e.path().filename().string();
    if (f.size() < 7 || f[0] != 'v' || !f.ends_with(".myom")) continue;
    std::uint64_t v = 0;
    const char* end = f.data() + f.size() - 5;
    const auto [p, err] = std::from_chars(f.data() + 1, end, v);
    if (err != std::errc() || p != end) continue;
    if (v > version) {
      version = v;
      best = e.path().string();
    }
  }
  return best;
}

std::string ModelStore::save_accepted(const model::ModelFile& m, const model::AdamState& optimizer) const {
  const std::string path = fmt::format("{}/models/v{}.myom", dir_, m.meta.model_version);
  model::save(m, path);
  if (!optimizer.m.empty()) save_optimizer(path, optimizer);
  return path;
}

std::string ModelStore::save_rejected(const model::ModelFile& m, const std::string& reason,
                                      const std::string& summary) const {
  const std::string base = fmt::format("{}/rejected/v{}-{}", dir_, m.meta.model_version, runtime::now_ns());
  model::save(m, base + ".myom");
  std::ofstream(base + ".reason.txt") << reason << "\n" << summary << "\n";
  return base;
}

}  // namespace myoflow::adapt
