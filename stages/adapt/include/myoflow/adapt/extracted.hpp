#pragma once
// Training data on disk: a folder written by `myoflow extract` (<set>.npy, labels.npy,
// windows.npy), and the mapping from a source's gesture ids to a model's class indices. One
// reader for the tools, the adapt stage and the benchmarks.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/model/model_file.hpp"

namespace myoflow::adapt {

struct Extracted {
  Dataset data;                     // y: the labels as written (gesture ids, -1 unknown)
  std::vector<std::size_t> shape;   // one window's shape
};

/// Reads `<dir>/<set>.npy` with its labels.npy and windows.npy (recording ids). Throws
/// Error(Exit::data) naming the folder for a missing file, no window, or sizes that disagree.
Extracted read_extracted(const std::string& dir, const std::string& set);

/// Per label, its position in `classes` (the class index), or -1 for an id that is not a class.
std::vector<std::int32_t> class_indices(std::span<const std::int32_t> labels, std::span<const std::int32_t> classes);

/// The gesture ids of a model's classes: its class names when they are all integers, else 0..K-1.
std::vector<std::int32_t> class_ids(const model::ModelMeta& meta);

}  // namespace myoflow::adapt
