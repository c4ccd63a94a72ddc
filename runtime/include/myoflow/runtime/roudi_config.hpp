#pragma once
// RouDi's shared-memory pools, derived from the schema sizes so that every topic type fits:
// one pool for the iceoryx payload (sizeof T) and one for Cyclone DDS's (sizeof T plus its
// 56-byte iceoryx_header_t, rounded up). RouDi's rules: pools ascending, and size + 40 (the chunk
// header) a multiple of 8 — so every size here is a multiple of 8. Violating either aborts RouDi.

#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::runtime {

inline constexpr std::uint64_t cyclone_shm_overhead_bytes = 64;  // 56-byte header, aligned

struct Mempool {
  std::uint64_t size;   // chunk payload bytes
  std::uint32_t count;  // chunks
};

/// Pools for every topic type, ascending; sizes within 1/8 of each other share one pool.
std::vector<Mempool> default_mempools();
/// The RouDi TOML for these pools. With a group, only its members may read and write the payload
/// segment (iceoryx's segment access control: `reader`/`writer` of the [[segment]]).
std::string render_roudi_toml(const std::vector<Mempool>& pools, const std::string& group = "");
/// Payload bytes of the largest chunk the running RouDi offers: MYOFLOW_IOX_MAX_CHUNK_BYTES if
/// set (whoever starts RouDi with another config sets it), else that of default_mempools().
std::uint64_t max_chunk_payload_bytes();
/// Bytes of /dev/shm a RouDi with these pools reserves (its ~66 MB management segment included).
std::uint64_t shm_bytes(const std::vector<Mempool>& pools);

}  // namespace myoflow::runtime
