#include "myoflow/model/global_avg_pool.hpp"

namespace myoflow::model {

ConstTensorView GlobalAvgPool::forward(ConstTensorView in, Mode) {
  const Dims d{in.dims.n, 1, 1, in.dims.c};
  const std::size_t spatial = in.dims.h * in.dims.w;
  in_dims_ = in.dims;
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

ConstTensorView GlobalAvgPool::backward(ConstTensorView dy) {
  const std::size_t spatial = in_dims_.h * in_dims_.w, c = in_dims_.c;
  if (spatial == 1) return {dy.data, in_dims_};
  dx_.resize(in_dims_);
  const float inv = static_cast<float>(1.0 / static_cast<double>(spatial));
  for (std::size_t i = 0; i < in_dims_.n; ++i) {
    const float* d = dy.data + i * c;
    float* dx = dx_.data() + i * spatial * c;
    for (std::size_t p = 0; p < spatial; ++p)
      for (std::size_t j = 0; j < c; ++j) dx[p * c + j] = d[j] * inv;
  }
  return dx_.view();
}

}  // namespace myoflow::model
