#pragma once
// Import of a PyTorch state_dict exported as one .npy per tensor (the layout of the fixtures'
// models/<net>/init/, adam_step/ and bn_after_train_forward/ folders): <folder>/<key>.npy, key
// the state_dict key, e.g. "_network_TCN.0.conv1.weight_v.npy". Any dtype the .npy reader takes
// (float32 files are exact; float64 is rounded to float32). Other files (manifest.json) are
// ignored. The reference's `.net.N.` aliases are accepted as keys; a tensor given under both
// names must hold the same values.
//
// All or nothing: every file is read and checked before the first value is written, so a
// refused folder leaves the network as it was. One Error(Exit::data) lists every problem:
// missing keys, keys the network does not have or that are outside `subset`, and each shape
// mismatch with the key and both shapes, non-finite values.

#include <string>

#include "myoflow/model/network.hpp"

namespace myoflow::model {

enum class StateSubset {
  all,         // every parameter and buffer (a full state_dict, e.g. init/)
  parameters,  // trainable tensors only (e.g. adam_step/)
  buffers,     // batch-norm buffers only (e.g. bn_after_train_forward/)
};

/// Reads `folder` into `net`. Throws Error(Exit::data) as described above, naming the folder.
void import_state_dict(Network& net, const std::string& folder, StateSubset subset = StateSubset::all);

}  // namespace myoflow::model
