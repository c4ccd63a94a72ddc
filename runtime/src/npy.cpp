#include "myoflow/runtime/npy.hpp"

#include <bit>
#include <cstring>
#include <fstream>
#include <numeric>
#include <regex>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::runtime {
namespace {

static_assert(std::endian::native == std::endian::little, "the .npy code assumes a little-endian host");

template <class T> void convert(const char* raw, std::size_t n, std::vector<double>& out) {
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, raw + i * sizeof(T), sizeof(T));
    out[i] = static_cast<double>(v);
  }
}

std::size_t item_size(const std::string& d) {
  if (d == "<f8" || d == "<i8") return 8;
  if (d == "<f4" || d == "<i4") return 4;
  if (d == "<i2") return 2;
  if (d == "|i1" || d == "|u1") return 1;
  return 0;
}

template <class T>
void write_impl(const std::string& path, const std::vector<std::size_t>& shape, const T* values, const char* descr) {
  std::string dims;
  for (std::size_t i = 0; i < shape.size(); ++i) dims += fmt::format("{}{}", i ? ", " : "", shape[i]);
  if (shape.size() == 1) dims += ",";
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': ({}), }}", descr, dims);
  // Magic (6) + version (2) + length (2) + header, padded with spaces to a multiple of 64, ending in '\n'.
  const std::size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(Exit::data, "cannot write {}", path);
  const auto hl = static_cast<std::uint16_t>(header.size());
  out.write("\x93NUMPY\x01\x00", 8);
  out.write(reinterpret_cast<const char*>(&hl), 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  const std::size_t n = std::accumulate(shape.begin(), shape.end(), std::size_t{1}, std::multiplies<>());
  out.write(reinterpret_cast<const char*>(values), static_cast<std::streamsize>(n * sizeof(T)));
  if (!out) throw Error(Exit::data, "write to {} failed", path);
}

}  // namespace

double NpyArray::at(std::initializer_list<std::size_t> index) const {
  std::size_t flat = 0, k = 0;
  for (std::size_t i : index) flat = flat * (k < shape.size() ? shape[k++] : 1) + i;
  if (flat >= values.size()) throw Error(Exit::software, "npy index out of range");
  return values[flat];
}

NpyArray read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(Exit::data, "{}: cannot open", path);
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    throw Error(Exit::data, "{}: not a .npy file (bad magic)", path);
  std::size_t header_len = 0;
  if (magic[6] == 1) {
    std::uint16_t l = 0;
    in.read(reinterpret_cast<char*>(&l), 2);
    header_len = l;
  } else if (magic[6] == 2 || magic[6] == 3) {
    std::uint32_t l = 0;
    in.read(reinterpret_cast<char*>(&l), 4);
    header_len = l;
  } else {
    throw Error(Exit::data, "{}: unsupported .npy version {}", path, static_cast<int>(magic[6]));
  }
  if (!in || header_len > 65536) throw Error(Exit::data, "{}: truncated or oversized .npy header", path);
  std::string header(header_len, '\0');
  if (!in.read(header.data(), static_cast<std::streamsize>(header_len))) throw Error(Exit::data, "{}: truncated header", path);

  NpyArray a;
  std::smatch m;
  if (!std::regex_search(header, m, std::regex(R"('descr'\s*:\s*'([^']+)')")))
    throw Error(Exit::data, "{}: header has no descr", path);
  a.dtype = m[1];
  if (std::regex_search(header, m, std::regex(R"('fortran_order'\s*:\s*True)")))
    throw Error(Exit::data, "{}: Fortran-order arrays are not supported; save with C order", path);
  if (!std::regex_search(header, m, std::regex(R"('shape'\s*:\s*\(([^)]*)\))")))
    throw Error(Exit::data, "{}: header has no shape", path);
  const std::string dims = m[1];
  const std::regex number(R"(\d+)");
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), number); it != std::sregex_iterator(); ++it)
    a.shape.push_back(std::stoull(it->str()));
  const std::size_t n = std::accumulate(a.shape.begin(), a.shape.end(), std::size_t{1}, std::multiplies<>());
  const std::size_t isz = item_size(a.dtype);
  if (isz == 0)
    throw Error(Exit::data, "{}: dtype '{}' is not supported (use <f8, <f4, <i8, <i4, <i2, |i1 or |u1)", path, a.dtype);
  if (n > (std::size_t{1} << 32)) throw Error(Exit::data, "{}: {} elements is too many", path, n);
  std::vector<char> raw(n * isz);
  if (!in.read(raw.data(), static_cast<std::streamsize>(raw.size())))
    throw Error(Exit::data, "{}: truncated: expected {} bytes of data", path, raw.size());
  if (a.dtype == "<f8") convert<double>(raw.data(), n, a.values);
  else if (a.dtype == "<f4") convert<float>(raw.data(), n, a.values);
  else if (a.dtype == "<i8") convert<std::int64_t>(raw.data(), n, a.values);
  else if (a.dtype == "<i4") convert<std::int32_t>(raw.data(), n, a.values);
  else if (a.dtype == "<i2") convert<std::int16_t>(raw.data(), n, a.values);
  else if (a.dtype == "|i1") convert<std::int8_t>(raw.data(), n, a.values);
  else convert<std::uint8_t>(raw.data(), n, a.values);
  return a;
}

void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const float* values) {
  write_impl(path, shape, values, "<f4");
}
void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const double* values) {
  write_impl(path, shape, values, "<f8");
}
void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const std::int32_t* values) {
  write_impl(path, shape, values, "<i4");
}

}  // namespace myoflow::runtime
