#pragma once
// The reference's Spectrogram ConvNet (SpectrogramConvNet; reference notes section 2):
//
//   input (B, 4, 10, 24) [frame][electrode][frequency], PyTorch's NCHW
//   4 blocks: weight-norm Conv2d (16 x 4x7, 32 x 3x7, 64 x 3x7, 128 x 3x6; bias; no padding)
//             -> BatchNorm2d (momentum 0.99 PyTorch convention, eps 1e-3) -> LeakyReLU(0.1)
//             -> Dropout2d(0.5)
//   shapes (B,16,7,18) -> (B,32,5,12) -> (B,64,3,6) -> (B,128,1,1)
//   global average pool -> features (B, 128)
//   gesture head Linear(128 -> n_classes) -> logits; domain head: gradient reversal -> Linear(128 -> 2)
//
// 205,645 parameters for 11 classes with both heads (parameter_count()).
// State_dict keys (PyTorch): "_network_TCN.<b>.conv1.{bias,weight_g,weight_v}",
// "_network_TCN.<b>.batch_norm1.{weight,bias,running_mean,running_var,num_batches_tracked}",
// "_output.{weight,bias}", "_output_discriminator.{weight,bias}"; the reference's aliases
// "_network_TCN.<b>.net.0.*" (conv1) and ".net.1.*" (batch_norm1) are accepted too.
//
// Internally the input is permuted once to NHWC (10, 24, 4) and every activation stays NHWC
// (tensor.hpp); the outputs do not depend on it. Other input sizes and kernels work if every
// block keeps a positive extent; global pooling then averages what is left.
// See network.hpp for the forward, allocation and threading contract.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "myoflow/model/batch_norm.hpp"
#include "myoflow/model/conv2d.hpp"
#include "myoflow/model/dropout.hpp"
#include "myoflow/model/global_avg_pool.hpp"
#include "myoflow/model/gradient_reversal.hpp"
#include "myoflow/model/leaky_relu.hpp"
#include "myoflow/model/linear.hpp"
#include "myoflow/model/network.hpp"

namespace myoflow::model {

struct ConvNetConfig {
  std::size_t n_classes = 11;
  std::size_t in_channels = 4;  // spectrogram frames
  std::size_t in_height = 10;   // electrodes
  std::size_t in_width = 24;    // frequency bins
  std::vector<std::size_t> kernels = {16, 32, 64, 128};  // output channels per block
  std::vector<std::array<std::size_t, 2>> kernel_sizes = {{4, 7}, {3, 7}, {3, 7}, {3, 6}};  // (electrode, frequency)
  float dropout = 0.5f;        // Dropout2d after each block
  float leaky_slope = 0.1f;
  double bn_eps = 1e-3;
  double bn_momentum = 0.99;   // PyTorch convention (batch_norm.hpp)
  float reversal_lambda = 1.0f;
  std::uint64_t seed = 0;      // initialisation and dropout masks
};

class SpectrogramConvNet final : public Network {
 public:
  /// Throws Error(usage) for no class, no block, kernel lists of different lengths, or a block
  /// whose kernel is larger than its input.
  explicit SpectrogramConvNet(const ConvNetConfig& cfg = {});

  const ConvNetConfig& config() const noexcept { return cfg_; }
  std::string architecture() const override { return "spectrogram-convnet"; }
  Shape input_shape() const override { return {cfg_.in_channels, cfg_.in_height, cfg_.in_width}; }
  std::size_t n_classes() const noexcept override { return cfg_.n_classes; }
  std::size_t feature_size() const noexcept override { return cfg_.kernels.back(); }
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
    Conv2d conv;
    BatchNorm bn;
    LeakyRelu act;
    Dropout drop;
    ConstTensorView input;  // conv's input in the last forward
  };
  ConvNetConfig cfg_;
  Tensor x_;                  // the input permuted to NHWC (B, in_height, in_width, in_channels)
  std::vector<Block> blocks_;
  GlobalAvgPool pool_;
  Linear head_;               // _output
  GradientReversal reversal_;
  Linear domain_;             // _output_discriminator
  Tensor dfeat_;              // (batch, features): dL/d features from both heads
};

}  // namespace myoflow::model
