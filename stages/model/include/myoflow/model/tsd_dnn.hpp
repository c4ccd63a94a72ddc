#pragma once
// The reference's TSD DNN (TSD_Network; reference notes section 3):
//
//   input (B, n_inputs): the TSD vector, 385 values for 10 channels, no normalisation
//   3 blocks: weight-norm Linear (-> 200, bias) -> BatchNorm1d (momentum 0.99 PyTorch
//             convention, eps 1e-3) -> LeakyReLU(0.1) -> Dropout(0.5)
//   features (B, 200) = output of block 3
//   gesture head Linear(200 -> n_classes) -> logits; domain head: gradient reversal -> Linear(200 -> 2)
//
// 162,013 parameters for 385 inputs and 11 classes with both heads (parameter_count()).
// State_dict keys (PyTorch): "_network.<b>.fully_connected_1.{bias,weight_g,weight_v}",
// "_network.<b>.batch_norm1.{weight,bias,running_mean,running_var,num_batches_tracked}",
// "_output.{weight,bias}", "_output_discriminator.{weight,bias}"; the reference's aliases
// "_network.<b>.net.0.*" and ".net.1.*" are accepted too.
// Any input length and hidden widths work. See network.hpp for the forward contract.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "myoflow/model/batch_norm.hpp"
#include "myoflow/model/dropout.hpp"
#include "myoflow/model/gradient_reversal.hpp"
#include "myoflow/model/leaky_relu.hpp"
#include "myoflow/model/linear.hpp"
#include "myoflow/model/network.hpp"

namespace myoflow::model {

struct TsdDnnConfig {
  std::size_t n_classes = 11;
  std::size_t n_inputs = 385;                     // TSD values (10 channels: 385)
  std::vector<std::size_t> hidden = {200, 200, 200};
  float dropout = 0.5f;                           // element-wise, after each block
  float leaky_slope = 0.1f;
  double bn_eps = 1e-3;
  double bn_momentum = 0.99;                      // PyTorch convention (batch_norm.hpp)
  float reversal_lambda = 1.0f;
  std::uint64_t seed = 0;                         // initialisation and dropout masks
};

class TsdDnn final : public Network {
 public:
  /// Throws Error(usage) for no class, no input, no block or a zero width.
  explicit TsdDnn(const TsdDnnConfig& cfg = {});

  const TsdDnnConfig& config() const noexcept { return cfg_; }
  std::string architecture() const override { return "tsd-dnn"; }
  Shape input_shape() const override { return {cfg_.n_inputs}; }
  std::size_t n_classes() const noexcept override { return cfg_.n_classes; }
  std::size_t feature_size() const noexcept override { return cfg_.hidden.back(); }
  std::vector<float> effective_weight(const std::string& layer) override;
  void initialise(std::uint64_t seed) override;
  void set_dropout(float p) override;
  float dropout() const noexcept override { return cfg_.dropout; }
  void set_bn_momentum(double momentum) override;
  double bn_momentum() const noexcept override { return cfg_.bn_momentum; }

 protected:
  void collect(std::vector<TensorRef>& out) override;
  std::vector<std::pair<std::string, std::string>> aliases() const override;
  void reserve_layers(std::size_t max_batch) override;
  void run(const float* input, std::size_t batch, Mode mode, Outputs& out) override;
  void layers_changed() noexcept override;
  void backprop(ConstTensorView features, ConstTensorView d_gesture, ConstTensorView d_domain,
                float* d_input) override;

 private:
  struct Block {
    Linear fc;
    BatchNorm bn;
    LeakyRelu act;
    Dropout drop;
    ConstTensorView input;  // fc's input in the last forward
  };
  TsdDnnConfig cfg_;
  Tensor x_;       // train mode: a copy of the input (backward reads it)
  Tensor dfeat_;   // (batch, features): dL/d features from both heads
  std::vector<Block> blocks_;
  Linear head_;    // _output
  GradientReversal reversal_;
  Linear domain_;  // _output_discriminator
};

}  // namespace myoflow::model
