#pragma once
// Named tensors: how every parameter and buffer of a network is addressed by its PyTorch
// state_dict key (e.g. "_network_TCN.0.conv1.weight_v") and checked against its shape.
//
// Layout: PyTorch's, C order. Conv weights (out, in, kh, kw), cross-correlation; linear
// weights (out, in); weight-norm magnitudes g (out, 1, 1, 1) for conv and (out, 1) for linear;
// biases and batch-norm tensors (channels); num_batches_tracked is an int64 scalar, shape {}.
//
// A TensorRef points into the layer that owns the storage; it is valid until that layer is
// destroyed or moved. Layers hand out refs on demand (collect()), so moving a network is safe.
// `grad` points at the tensor's gradient buffer (parameters only; same shape, same layout),
// which backward accumulates into and Network::zero_grad() clears.

#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::model {

using Shape = std::vector<std::size_t>;

enum class TensorKind {
  parameter,  // trainable, counted by parameter_count(), named by parameter_names()
  buffer,     // batch-norm running statistics and counters, not trainable
};

struct TensorRef {
  std::string name;                // state_dict key (a layer gives its suffix, the network prefixes it)
  Shape shape;                     // PyTorch shape; {} is a scalar
  TensorKind kind = TensorKind::parameter;
  float* f32 = nullptr;            // float tensors, C order
  std::int64_t* i64 = nullptr;     // integer buffers (num_batches_tracked)
  float* grad = nullptr;           // parameters: dL/d tensor, C order; nullptr for buffers
  std::size_t numel() const noexcept {
    std::size_t n = 1;
    for (auto d : shape) n *= d;
    return n;
  }
};

/// "(200, 385)"; "()" for a scalar.
std::string shape_string(const Shape& shape);

/// Number of elements of a shape (1 for a scalar).
std::size_t shape_numel(const Shape& shape) noexcept;

}  // namespace myoflow::model
