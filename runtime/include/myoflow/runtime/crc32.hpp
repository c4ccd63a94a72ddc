#pragma once
// CRC-32 (IEEE 802.3: the zlib, PNG and gzip polynomial 0xEDB88320, reflected, initial and final
// value 0xFFFFFFFF). Check value: crc32_ieee(0, "123456789", 9) == 0xCBF43926. It continues
// across calls: crc32_ieee(crc32_ieee(0, a, n), b, m) is the CRC of a followed by b. The one CRC
// of the file formats that detect torn writes (the adapt session store, recordings) and of
// ModelUpdate payloads. Thread-safe; no allocation.

#include <cstddef>
#include <cstdint>

namespace myoflow::runtime {

std::uint32_t crc32_ieee(std::uint32_t crc, const void* data, std::size_t n) noexcept;

}  // namespace myoflow::runtime
