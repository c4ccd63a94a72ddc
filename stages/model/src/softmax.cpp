#include "myoflow/model/softmax.hpp"

#include <cmath>

namespace myoflow::model {

void softmax(ConstTensorView logits, TensorView probs) noexcept {
  const std::size_t rows = logits.dims.rows(), k = logits.dims.c;
  for (std::size_t r = 0; r < rows; ++r) {
    const float* z = logits.data + r * k;
    float* p = probs.data + r * k;
    float mx = z[0];
    for (std::size_t j = 1; j < k; ++j) mx = z[j] > mx ? z[j] : mx;
    double sum = 0.0;
    for (std::size_t j = 0; j < k; ++j) {
      p[j] = std::exp(z[j] - mx);
      sum += static_cast<double>(p[j]);
    }
    const float inv = static_cast<float>(1.0 / sum);
    for (std::size_t j = 0; j < k; ++j) p[j] *= inv;
  }
}

}  // namespace myoflow::model
