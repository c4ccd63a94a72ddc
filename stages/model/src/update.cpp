#include "myoflow/model/update.hpp"

#include <cstring>

#include "myoflow/runtime/crc32.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

void fill_update(msg::ModelUpdate& u, std::span<const std::uint8_t> bytes, std::uint64_t version) {
  if (bytes.empty() || bytes.size() > sizeof u.payload)
    throw Error(Exit::data, "a model of {} bytes does not fit a ModelUpdate (1 to {} bytes)", bytes.size(), sizeof u.payload);
  u.version = version;
  u.architecture = 0;
  u.byte_length = static_cast<std::uint32_t>(bytes.size());
  std::memcpy(u.payload, bytes.data(), bytes.size());
  u.crc32 = runtime::crc32_ieee(0, u.payload, bytes.size());
  u.reserved = 0;
}

std::span<const std::uint8_t> update_bytes(const msg::ModelUpdate& u, std::string& why) {
  const std::size_t n = u.byte_length;
  if (n == 0 || n > sizeof u.payload) {
    why = n == 0 ? "no payload" : "a length past the payload";
    return {};
  }
  why.clear();
  return {u.payload, n};
}

bool payload_intact(std::span<const std::uint8_t> bytes, std::uint32_t crc32) {
  return runtime::crc32_ieee(0, bytes.data(), bytes.size()) == crc32;
}

}  // namespace myoflow::model
