// The one CRC-32 (zlib's, behind runtime/crc32.hpp): the standard check value, continuation across calls,
// and the bit-by-bit definition at every length and alignment.

#include "myoflow/runtime/crc32.hpp"

#include <doctest/doctest.h>

#include <random>
#include <vector>

using myoflow::runtime::crc32_ieee;

namespace {

std::uint32_t bitwise(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return ~c;
}

}  // namespace

TEST_SUITE("runtime.crc32") {

TEST_CASE("crc32 of 123456789 is 0xCBF43926 and continues across calls") {
  const char* s = "123456789";
  CHECK(crc32_ieee(0, s, 9) == 0xCBF43926u);
  CHECK(crc32_ieee(crc32_ieee(0, s, 4), s + 4, 5) == 0xCBF43926u);
  CHECK(crc32_ieee(0, s, 0) == 0u);
  CHECK(crc32_ieee(0xCBF43926u, nullptr, 0) == 0xCBF43926u);  // nothing added: the running CRC stays
}

TEST_CASE("crc32 equals the bit-by-bit definition at lengths 0 to 300 and every alignment") {
  std::mt19937 rng(5);
  std::vector<std::uint8_t> b(320);
  for (auto& x : b) x = static_cast<std::uint8_t>(rng());
  for (std::size_t start = 0; start < 8; ++start)
    for (std::size_t n = 0; n <= 300; ++n) REQUIRE(crc32_ieee(0, b.data() + start, n) == bitwise(b.data() + start, n));
}

}  // TEST_SUITE
