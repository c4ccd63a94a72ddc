#pragma once
// The user's model folder, kept by the adapt stage (docs/selfcal.md "Sessions across days"):
//   <dir>/models/v<N>.myom (+ .adam)       every accepted candidate, by version
//   <dir>/rejected/v<N>-<ns>.myom           every refused one, with v<N>-<ns>.reason.txt
// The newest accepted model is what a restarted stage serves.

#include <cstdint>
#include <string>

#include "myoflow/model/adam.hpp"
#include "myoflow/model/model_file.hpp"

namespace myoflow::adapt {

class ModelStore {
 public:
  /// Creates <dir>/models and <dir>/rejected if missing.
  explicit ModelStore(std::string dir);

  /// The path of the accepted model with the highest version above `version` (which it then
  /// holds), or "" if there is none.
  std::string newest(std::uint64_t& version) const;
  /// Saves an accepted candidate (and its optimiser state when not empty); returns its path.
  std::string save_accepted(const model::ModelFile& m, const model::AdamState& optimizer) const;
  /// Saves a refused candidate with the guard's reason; returns the path without extension.
  std::string save_rejected(const model::ModelFile& m, const std::string& reason, const std::string& summary) const;
  const std::string& dir() const noexcept { return dir_; }

 private:
  std::string dir_;
};

}  // namespace myoflow::adapt
