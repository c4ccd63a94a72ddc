#pragma once
// Float32 activation tensors for the networks: one layout for everything between layers.
//
// Layout: (n, h, w, c) row-major, "NHWC" — channel fastest, then width, height, example:
//   element (i, y, x, ch) is data[((i * h + y) * w + x) * c + ch].
// Dense activations are the case h = w = 1: (batch, features) row-major. Seen as a matrix, any
// activation is (rows = n * h * w) x (cols = c), row-major, which is how batch norm, dropout and
// the GEMM kernels see it (ggml/MiniDNN habit: the layout is written beside each buffer).
//
// PyTorch's conv activations are NCHW; the networks take their input in PyTorch's layout and
// permute once (see convnet.hpp). Parameters keep PyTorch's layout (named_tensor.hpp).
//
// Ownership: a view borrows; a Tensor owns its buffer and only allocates when asked for more
// elements than it ever held (reserve() ahead of the hot path, then resize() is free).
// Not thread-safe; one owner.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace myoflow::model {

/// Train mode: batch statistics in batch norm (running statistics updated), dropout active,
/// weight norm recomputed. Eval mode: running statistics, no dropout, cached weights.
enum class Mode { train, eval };

/// Extents of an NHWC tensor.
struct Dims {
  std::size_t n = 0;  // examples in the batch
  std::size_t h = 1;  // height (conv: electrodes)
  std::size_t w = 1;  // width (conv: frequency bins)
  std::size_t c = 0;  // channels / features, fastest
  std::size_t rows() const noexcept { return n * h * w; }
  std::size_t per_example() const noexcept { return h * w * c; }
  std::size_t numel() const noexcept { return n * h * w * c; }
  bool operator==(const Dims&) const = default;
};

/// Row-major float matrix type and maps over tensor buffers (no copies).
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix>;
using ConstMatrixMap = Eigen::Map<const RowMatrix>;

/// Read-only view of an NHWC tensor.
struct ConstTensorView {
  const float* data = nullptr;
  Dims dims;
  /// (rows = n*h*w) x c, row-major.
  ConstMatrixMap matrix() const noexcept {
    return {data, static_cast<Eigen::Index>(dims.rows()), static_cast<Eigen::Index>(dims.c)};
  }
  /// Example i: h*w*c contiguous values.
  const float* example(std::size_t i) const noexcept { return data + i * dims.per_example(); }
};

/// Writable view of an NHWC tensor.
struct TensorView {
  float* data = nullptr;
  Dims dims;
  MatrixMap matrix() const noexcept {
    return {data, static_cast<Eigen::Index>(dims.rows()), static_cast<Eigen::Index>(dims.c)};
  }
  float* example(std::size_t i) const noexcept { return data + i * dims.per_example(); }
  operator ConstTensorView() const noexcept { return {data, dims}; }
};

/// An owned NHWC buffer. resize() within the reserved capacity never allocates.
class Tensor {
 public:
  void reserve(std::size_t numel) { data_.reserve(numel); }
  void resize(const Dims& d) {
    dims_ = d;
    data_.resize(d.numel());
  }
  const Dims& dims() const noexcept { return dims_; }
  float* data() noexcept { return data_.data(); }
  const float* data() const noexcept { return data_.data(); }
  TensorView view() noexcept { return {data_.data(), dims_}; }
  ConstTensorView view() const noexcept { return {data_.data(), dims_}; }
  std::size_t capacity() const noexcept { return data_.capacity(); }

 private:
  std::vector<float> data_;  // NHWC, row-major, dims_.numel() values
  Dims dims_;
};

}  // namespace myoflow::model
