#include "myoflow/runtime/npy.hpp"

#include <bit>
#include <cstring>
#include <fstream>
#include <numeric>
#include <charconv>
#include <string_view>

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

std::string dims_text(const std::vector<std::size_t>& shape) {
  std::string t;
  for (std::size_t i = 0; i < shape.size(); ++i) t += fmt::format("{}{}", i ? ", " : "", shape[i]);
  return t;
}

// The header is a Python dict literal, e.g. {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }.
// Read by hand, not by std::regex: libstdc++'s regex recurses per character (a long header would
// overflow the stack) and is slow.
struct HeaderFields {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
};

HeaderFields parse_header(std::string_view h, const std::string& path) {
  auto skip = [&](std::size_t i) {
    while (i < h.size() && (h[i] == ' ' || h[i] == '\t' || h[i] == '\n')) ++i;
    return i;
  };
  // Index just past "'key'" and the ':' after it, or npos.
  auto value_of = [&](std::string_view key) -> std::size_t {
    const auto k = h.find(key);
    if (k == std::string_view::npos) return std::string_view::npos;
    const std::size_t c = skip(k + key.size());
    return c < h.size() && h[c] == ':' ? skip(c + 1) : std::string_view::npos;
  };
  HeaderFields f;
  std::size_t i = value_of("'descr'");
  const std::size_t close = i == std::string_view::npos || i >= h.size() || h[i] != '\'' ? std::string_view::npos : h.find('\'', i + 1);
  if (close == std::string_view::npos || close == i + 1) throw Error(Exit::data, "{}: header has no descr", path);
  f.descr = std::string(h.substr(i + 1, close - i - 1));
  i = value_of("'fortran_order'");
  f.fortran_order = i != std::string_view::npos && h.substr(i).starts_with("True");
  i = value_of("'shape'");
  if (i == std::string_view::npos || i >= h.size() || h[i] != '(') throw Error(Exit::data, "{}: header has no shape", path);
  i = skip(i + 1);
  while (i < h.size() && h[i] != ')') {
    std::size_t d = 0;
    const auto [end, ec] = std::from_chars(h.data() + i, h.data() + h.size(), d);
    if (ec != std::errc{} || end == h.data() + i)
      throw Error(Exit::data, "{}: header's shape is not a tuple of sizes (at '{}')", path, h.substr(i, 20));
    f.shape.push_back(d);
    i = skip(static_cast<std::size_t>(end - h.data()));
    if (i < h.size() && h[i] == ',') i = skip(i + 1);
    else if (i < h.size() && h[i] != ')') throw Error(Exit::data, "{}: header's shape is not a tuple of sizes", path);
  }
  if (i >= h.size()) throw Error(Exit::data, "{}: header's shape tuple is not closed", path);
  if (f.shape.size() > 32) throw Error(Exit::data, "{}: {} dimensions is too many", path, f.shape.size());
  return f;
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
  const HeaderFields f = parse_header(header, path);
  a.dtype = f.descr;
  if (f.fortran_order) throw Error(Exit::data, "{}: Fortran-order arrays are not supported; save with C order", path);
  a.shape = f.shape;
  const std::size_t isz = item_size(a.dtype);
  if (isz == 0)
    throw Error(Exit::data, "{}: dtype '{}' is not supported (use <f8, <f4, <i8, <i4, <i2, |i1 or |u1)", path, a.dtype);
  // The element count, checked against the bytes the file holds before anything is allocated.
  const std::streamoff start_at = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streamoff end_at = in.tellg();
  in.seekg(start_at);
  if (!in || start_at < 0 || end_at < start_at) throw Error(Exit::data, "{}: cannot measure the file (not a regular file?)", path);
  const auto data_start = static_cast<std::uint64_t>(start_at);
  const auto file_size = static_cast<std::uint64_t>(end_at);
  const std::uint64_t available = file_size > data_start ? file_size - data_start : 0;
  std::uint64_t n = 1;
  for (std::size_t d : a.shape) {
    if (d != 0 && n > available / isz / d)
      throw Error(Exit::data, "{}: truncated: shape ({}) needs more than the {} bytes of data the file holds", path,
                  dims_text(a.shape), available);
    n *= d;
  }
  if (n * isz > available)
    throw Error(Exit::data, "{}: truncated: expected {} bytes of data, the file holds {}", path, n * isz, available);
  std::vector<char> raw(static_cast<std::size_t>(n * isz));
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
void write_npy(const std::string& path, const std::vector<std::size_t>& shape, const std::int64_t* values) {
  write_impl(path, shape, values, "<i8");
}

}  // namespace myoflow::runtime
