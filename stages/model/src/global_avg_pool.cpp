#include "myoflow/model/global_avg_pool.hpp"

namespace myoflow::model {

ConstTensorView GlobalAvgPool::forward(ConstTensorView in, Mode) {
  const Dims d{in.dims.n, 1, 1, in.dims.c};
  const std::size_t spatial = in.dims.h * in.dims.w;
  if (spatial == 1) return {in.data, d};
  out_.resize(d);
  const std::size_t c = in.dims.c;
  const double inv = 1.0 / static_cast<double>(spatial);
  for (std::size_t i = 0; i < in.dims.n; ++i) {
    const float* xi = in.example(i);
    float* yi = out_.data() + i * c;
    for (std::size_t j = 0; j < c; ++j) {
      double s = 0.0;
      for (std::size_t p = 0; p < spatial; ++p) s += static_cast<double>(xi[p * c + j]);
      yi[j] = static_cast<float>(s * inv);
    }
  }
  return out_.view();
}

}  // namespace myoflow::model
