#pragma once
// A trained model ready to classify windows, whatever its architecture: what the infer stage
// and `myoflow predict` run. Made from a model file (model_file.hpp); networks and LDA alike.
//
//   auto c = make_classifier(load("user/models/v7.myom"));
//   std::int32_t g = c->classify(frame_values, probabilities);   // batch 1, eval mode
//
// classify() neither allocates nor throws: it returns -1 (and leaves the probabilities alone)
// for a window it cannot classify, i.e. of the wrong length or with a NaN/Inf value. Not
// thread-safe: one classifier per thread (networks own their scratch).

#include <cstdint>
#include <memory>
#include <span>

#include "myoflow/model/model_file.hpp"
#include "myoflow/model/network.hpp"

namespace myoflow::model {

class Classifier {
 public:
  virtual ~Classifier() = default;
  virtual const ModelMeta& meta() const noexcept = 0;
  virtual std::size_t n_inputs() const noexcept = 0;   // feature values per window
  virtual std::size_t n_classes() const noexcept = 0;
  /// Writes n_classes() probabilities; returns the most probable class, or -1.
  virtual std::int32_t classify(std::span<const float> features, std::span<float> probabilities) noexcept = 0;
  /// Probabilities of n windows (n x n_inputs() values) into n x n_classes(); eval mode, batched.
  /// Throws Error(data) naming the first window with a NaN/Inf value.
  virtual void classify_batch(const float* features, std::size_t n, float* probabilities) = 0;
};

/// The classifier a model file holds. Throws Error(Exit::data) naming the file for an unknown
/// architecture or tensors that do not fit it.
std::unique_ptr<Classifier> make_classifier(const ModelFile& file);

/// A network's whole state (parameters and buffers, state_dict keys) as a model file, with
/// meta.architecture and the "input_shape" key (e.g. "4,10,24") set from the network.
ModelFile to_model_file(const Network& net, ModelMeta meta);
/// The network a model file holds, every tensor loaded and checked; throws Error(Exit::data).
std::unique_ptr<Network> network_from_model_file(const ModelFile& file);

}  // namespace myoflow::model
