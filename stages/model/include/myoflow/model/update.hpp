#pragma once
// A model on the wire: the ModelUpdate message (schemas/model_update.idl) carries a model file's
// bytes (model_file.hpp) with their length and CRC-32 (runtime/crc32.hpp). Both ends use these
// functions, so a sender and a receiver can never disagree on what a valid update is. The
// message is the caller's (a loaned chunk, or a received one): nothing here allocates.

#include <cstdint>
#include <span>
#include <string>

#include "myoflow/schemas.hpp"

namespace myoflow::model {

/// Writes `bytes` into `u` as model `version`: payload, byte_length, crc32; architecture and
/// reserved 0. Its header is the caller's. Error(data) if the bytes are empty or do not fit.
void fill_update(msg::ModelUpdate& u, std::span<const std::uint8_t> bytes, std::uint64_t version);

/// The model file bytes of a received update as its length says, or an empty span if the length
/// is out of range (`why` then says so). The CRC is not checked here: a receiver copies the bytes
/// out of the chunk and checks them with payload_intact off its window path.
std::span<const std::uint8_t> update_bytes(const msg::ModelUpdate& u, std::string& why);

/// Whether `bytes` are what an update carrying this CRC-32 was sent with.
bool payload_intact(std::span<const std::uint8_t> bytes, std::uint32_t crc32);

}  // namespace myoflow::model
