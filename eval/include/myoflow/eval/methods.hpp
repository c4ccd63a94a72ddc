#pragma once
// The calibration methods `myoflow eval` compares, by name, on one (source, target) pair: the
// network arrives trained on the labelled source and leaves adapted. Only `recalibration`
// reads target labels (it is the supervised upper reference); every other method gets the
// target as adapt::Examples, windows only.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/adapt/train.hpp"
#include "myoflow/model/network.hpp"

namespace myoflow::eval {

/// Every method name run_method knows, in the order the tables list them.
const std::vector<std::string>& method_names();

struct MethodInputs {
  const adapt::Dataset* source = nullptr;           // labelled source (what the network was trained on)
  const adapt::Examples* target = nullptr;          // the unlabelled target windows
  const adapt::Dataset* target_labelled = nullptr;  // recalibration only: the same windows with labels
  std::vector<adapt::Dataset>* replay = nullptr;    // scadann: earlier sessions' pseudo-labelled windows (grows)
  std::shared_ptr<const model::AdamState> optimizer;  // the source training's Adam state, resumed
  std::size_t batch = 64;
  std::uint64_t seed = 1;
  int max_epochs = 0;                               // 0: the method's own limit
  // mv, scadann: pseudo-label the session as one sequence (look-back on), or every recording on
  // its own with no look-back (the reference's training-session protocol).
  bool per_recording = false;
  // scadann-bn, scadann-cal*: the windows' hop and length in seconds (the lengths rule); kanoga's
  // 30 / 10 samples at 200 Hz and 3DC's 150 / 50 at 1000 Hz alike.
  double hop_s = 0.05, window_s = 0.15;
};

/// Runs method `name` on `net`; returns the pseudo-labels it made (class index per target
/// window, -1 dropped), empty for methods that make none. Error(usage) for an unknown name.
std::vector<std::int32_t> run_method(const std::string& name, model::Network& net, const MethodInputs& in);

}  // namespace myoflow::eval
