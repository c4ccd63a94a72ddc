#pragma once
// Dropout, seeded. Train mode with p > 0: each element (element-wise, nn.Dropout) or each whole
// feature map of each example (channel-wise, nn.Dropout2d: one draw per (example, channel),
// shared by all h*w positions) is zeroed with probability p and the survivors are scaled by
// 1 / (1 - p). Eval mode, or p = 0: the identity, and the input view is returned as it is.
//
// Randomness: std::mt19937_64 seeded at construction (reseed() restarts it); each 64-bit draw
// makes two decisions in order, its high then its low 32 bits u, kept when u * 2^-32 >= p (an odd
// count's last draw uses only its high half). Same seed, same masks, on every platform.
//
// Backward: mask(), the factor (0 or 1/(1-p)) applied to each
// element (element-wise, rows x c) or each (example, channel) (channel-wise, n x c) in the last
// train forward; empty when the layer was the identity. dX = dY * mask.
// Allocation: only for a batch larger than any reserved or seen before. Not thread-safe.

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

struct DropoutConfig {
  float p = 0.5f;             // drop probability, [0, 1]
  bool channel_wise = false;  // true: Dropout2d
  std::uint64_t seed = 0;
};

class Dropout {
 public:
  /// Throws Error(usage) unless 0 <= p <= 1.
  explicit Dropout(const DropoutConfig& cfg);
  const DropoutConfig& config() const noexcept { return cfg_; }
  /// Changes p (e.g. 0 to reproduce a deterministic train-mode forward). Throws like the constructor.
  void set_probability(float p);
  void reseed(std::uint64_t seed) noexcept { rng_.seed(seed); }
  void reserve(std::size_t max_numel) {
    out_.reserve(max_numel);
    mask_.reserve(max_numel);
    dx_.reserve(max_numel);
  }
  ConstTensorView forward(ConstTensorView in, Mode mode);
  /// dy: dL/d output of the last forward. Returns dy * mask (dy itself when the layer was the
  /// identity), valid until the next backward.
  ConstTensorView backward(ConstTensorView dy);
  const std::vector<float>& mask() const noexcept { return mask_; }

 private:
  void apply_mask(const float* x, float* y, const Dims& dims) const noexcept;

  DropoutConfig cfg_;
  std::mt19937_64 rng_;
  std::vector<float> mask_;  // see above
  Tensor out_;               // same dims as the input
  Tensor dx_;                // same dims as the input
};

}  // namespace myoflow::model
