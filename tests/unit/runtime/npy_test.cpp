// The .npy reader on headers and sizes that lie: each is refused with Error(Exit::data) before
// anything is allocated for it, and a long header is read without recursion.

#include "myoflow/runtime/npy.hpp"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <doctest/doctest.h>

#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

// A version-1 .npy file with this header (padded to 64 bytes, '\n'-terminated) and data.
std::string npy_file(const std::string& name, std::string header, const std::string& data) {
  const std::size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header += '\n';
  const auto path = (std::filesystem::temp_directory_path() / ("myoflow-npy-test-" + name + ".npy")).string();
  std::ofstream out(path, std::ios::binary);
  const auto len = static_cast<std::uint16_t>(header.size());
  out.write("\x93NUMPY\x01\x00", 8);
  out.write(reinterpret_cast<const char*>(&len), 2);
  out << header << data;
  return path;
}

std::string error_of(const std::string& path) {
  try {
    read_npy(path);
  } catch (const Error& e) {
    CHECK(e.code() == Exit::data);
    return e.what();
  }
  FAIL("no Error thrown");
  return {};
}

}  // namespace

TEST_SUITE("runtime.npy") {

TEST_CASE("a shape of 2^40 x 2^40 float32 values over 8 bytes of data is refused as truncated, not allocated") {
  const auto path = npy_file("huge", "{'descr': '<f4', 'fortran_order': False, 'shape': (1099511627776, 1099511627776), }",
                             std::string(8, '\0'));
  CHECK(error_of(path).find("truncated") != std::string::npos);
  std::filesystem::remove(path);
}

TEST_CASE("a shape whose product wraps around 2^64 is refused, not read as a small array") {
  // 2^32 * 2^32 = 2^64 wraps to 0 in 64 bits: the old reader took it for an empty array.
  const auto path = npy_file("wrap", "{'descr': '|u1', 'fortran_order': False, 'shape': (4294967296, 4294967296), }", "");
  CHECK(error_of(path).find("truncated") != std::string::npos);
  std::filesystem::remove(path);
}

TEST_CASE("a shape size beyond 64 bits or not a number is refused with the header's text") {
  const auto big = npy_file("big", "{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999999,), }", "");
  CHECK(error_of(big).find("not a tuple of sizes") != std::string::npos);
  const auto word = npy_file("word", "{'descr': '<f4', 'fortran_order': False, 'shape': (3, x), }", "");
  CHECK(error_of(word).find("not a tuple of sizes") != std::string::npos);
  std::filesystem::remove(big);
  std::filesystem::remove(word);
}

TEST_CASE("a 60000-character header is read without recursion and its array returned") {
  // libstdc++'s std::regex, which read headers before, recursed per character of such a header.
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'note': '" + std::string(60000, 'x') + "', }";
  const float v[2] = {1.5f, -2.0f};
  const auto path = npy_file("long", header, std::string(reinterpret_cast<const char*>(v), sizeof v));
  const NpyArray a = read_npy(path);
  CHECK(a.shape == std::vector<std::size_t>{2});
  CHECK(a.values == std::vector<double>{1.5, -2.0});
  std::filesystem::remove(path);
}

TEST_CASE("a header without descr or shape, or a Fortran-order array, is refused saying which") {
  const auto no_descr = npy_file("nodescr", "{'fortran_order': False, 'shape': (2,), }", std::string(8, '\0'));
  CHECK(error_of(no_descr).find("no descr") != std::string::npos);
  const auto no_shape = npy_file("noshape", "{'descr': '<f4', 'fortran_order': False, }", std::string(8, '\0'));
  CHECK(error_of(no_shape).find("no shape") != std::string::npos);
  const auto fortran = npy_file("fortran", "{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", std::string(8, '\0'));
  CHECK(error_of(fortran).find("Fortran-order") != std::string::npos);
  for (const auto& p : {no_descr, no_shape, fortran}) std::filesystem::remove(p);
}

}  // TEST_SUITE
