#pragma once
// A model on the wire: the ModelUpdate message (schemas/model_update.idl) carries a model file's
// bytes (model_file.hpp) with their length and CRC-32 (runtime/crc32.hpp). Both ends use these
// two functions, so a sender and a receiver can never disagree on what a valid update is. The
// message is the caller's (a loaned chunk, or a received one): nothing here allocates.

#include <cstdint>
#include <span>
#include <string>

#include "myoflow/schemas.hpp"

namespace myoflow::model {

/// Writes `bytes` into `u` as model `version`: payload, byte_length, crc32; architecture and
/// reserved 0. Its header is the caller's. Error(data) if the bytes are empty or do not fit.
void fill_update(msg::ModelUpdate& u, std::span<const std::uint8_t> bytes, std::uint64_t version);

/// The model file bytes of a received update, or an empty span if its length is out of range or
/// its CRC does not match; `why` then says which.
std::span<const std::uint8_t> update_payload(const msg::ModelUpdate& u, std::string& why);

}  // namespace myoflow::model
