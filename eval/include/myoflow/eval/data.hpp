#pragma once
// Training data for `myoflow train|adapt|evaluate`: windows from a source URI run through the
// same ingest -> filter -> features path as `myoflow extract` (so a model sees online what it
// was trained on), or read back from a folder that `myoflow extract` wrote.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/model/model_file.hpp"
#include "myoflow/model/network.hpp"

namespace myoflow::eval {

struct DataSpec {
  std::string source;                 // a source URI, or a folder written by `myoflow extract`
  std::string features = "tsd";       // the feature set (one)
  std::vector<std::string> options;   // <set>.<key>=<value>
  std::string filter = "streaming";   // streaming | reference | none
  double window_ms = 150, hop_ms = 50;
};

struct LoadedData {
  adapt::Dataset data;                // y: class index per window, -1 where unknown or not a class
  std::vector<std::int32_t> labels;   // the source's own label per window (gesture id, -1 unknown)
  std::vector<std::size_t> shape;     // one window's shape
  std::uint32_t n_channels = 0;
  double sample_rate_hz = 0;
  std::string description;
};

/// classes: the gesture ids that are classes, in class order (data.y = position); empty = every
/// id found, ascending.
LoadedData load_data(const DataSpec& spec, const std::vector<std::int32_t>& classes = {});

/// Several feature sets of one source in one pass (spec.features is ignored): one LoadedData per
/// set, in the order of `sets`, each as load_data(spec with that set, classes) would give.
std::vector<LoadedData> load_sets(const DataSpec& spec, const std::vector<std::string>& sets,
                                  const std::vector<std::int32_t>& classes = {});

/// The windows of `d` whose source label is one of `classes`, labelled by position in it.
adapt::Dataset with_classes(const LoadedData& d, const std::vector<std::int32_t>& classes, const char* what);

/// The DataSpec a model file describes (feature set, filter, window), for `source`.
DataSpec spec_from_model(const model::ModelMeta& meta, const std::string& source);

/// Windows of `d` whose y >= 0 (the labelled ones), for training; throws Error(data) naming
/// `what` if none is.
adapt::Dataset labelled_only(const adapt::Dataset& d, const char* what);

/// A fresh network for windows of `shape`: "tsd-dnn" (a vector) or "convnet" (frames x
/// electrodes x bins); Error(usage) for another architecture or a shape it cannot read.
std::unique_ptr<model::Network> make_network(const std::string& arch, const std::vector<std::size_t>& shape,
                                             std::size_t classes, std::uint64_t seed);

/// The windows as an (n x example_size) double matrix, what model::Lda fits and predicts on.
Eigen::MatrixXd as_matrix(const adapt::Examples& e);

/// Accuracy of an LDA fitted on `train` (labelled windows), on `test`.
double lda_accuracy(const adapt::Dataset& train, const adapt::Dataset& test, std::size_t classes);

}  // namespace myoflow::eval
