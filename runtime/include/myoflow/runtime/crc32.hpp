#pragma once
// CRC-32 (IEEE 802.3: the zlib, PNG and gzip polynomial 0xEDB88320, reflected, initial and final
// value 0xFFFFFFFF), computed by zlib. Check value: crc32_ieee(0, "123456789", 9) == 0xCBF43926.
// It continues across calls: crc32_ieee(crc32_ieee(0, a, n), b, m) is the CRC of a followed by
// b. The one CRC of every format that detects torn or corrupted bytes: the adapt session store,
// recordings, model files, the bundled recording and ModelUpdate payloads. Thread-safe; no
// allocation.

#include <zlib.h>

#include <cstddef>
#include <cstdint>

namespace myoflow::runtime {

inline std::uint32_t crc32_ieee(std::uint32_t crc, const void* data, std::size_t n) noexcept {
  // zlib reads a null buffer as "give me the initial value" (0), whatever crc is: nothing to
  // add must leave the running CRC as it is.
  if (n == 0) return crc;
  return static_cast<std::uint32_t>(::crc32_z(crc, static_cast<const Bytef*>(data), n));
}

}  // namespace myoflow::runtime
