#pragma once
// Row-wise softmax: p[r][k] = exp(z[r][k] - max_k z[r]) / sum_k exp(z[r][k] - max_k z[r]).
// Subtracting the row maximum keeps it finite for any finite logits. The networks return logits
// (the gesture head has no softmax, as in the reference) and expose this as `probabilities`.
// Backward with cross-entropy (Network::backward): dZ = p - onehot(label), divided by the batch.
// No allocation; `probs` may alias `logits`.

#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

/// logits and probs: (rows, classes) row-major, same extents.
void softmax(ConstTensorView logits, TensorView probs) noexcept;

}  // namespace myoflow::model
