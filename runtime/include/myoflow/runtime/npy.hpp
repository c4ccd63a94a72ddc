#pragma once
// NumPy .npy files (format 1.0/2.0, little-endian, C order, no pickles): what the fixtures,
// `myoflow extract` and the npy: source read and write. Values are converted to double on
// reading whatever the stored dtype (<f8, <f4, <i8, <i4, <i2, |i1, |u1).

#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::runtime {

struct NpyArray {
  std::vector<std::size_t> shape;
  std::string dtype;           // as stored, e.g. "<f8"
  std::vector<double> values;  // C order
  std::size_t size() const noexcept { return values.size(); }
  /// Element at a multi-index (row-major); no bounds check beyond the total size.
  double at(std::initializer_list<std::size_t> index) const;
};

/// Reads a .npy file. Throws Error(Exit::data) naming the file and what is wrong.
NpyArray read_npy(const std::string& path);

/// Writes values (C order, of the given shape) as <f4, <f8, <i4 or <i8. Throws Error on I/O failure.
void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const float* values);
void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const double* values);
void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const std::int32_t* values);
void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const std::int64_t* values);  // <i8

}  // namespace myoflow::runtime
