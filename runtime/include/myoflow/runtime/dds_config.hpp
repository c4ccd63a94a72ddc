#pragma once
// The Cyclone DDS configurations myoflow runs with (deploy/cyclonedds-shm.xml and
// deploy/cyclonedds-udp.xml, compiled in): both pinned to the loopback interface, so no DDS
// process of ours ever sends to another address.

#include <string_view>

namespace myoflow::runtime {

enum class DdsConfig { shm, udp };

/// The XML of a configuration, as in deploy/.
std::string_view dds_config_xml(DdsConfig which) noexcept;

/// If CYCLONEDDS_URI is unset, sets it to `fallback` and logs that it did. Returns whether
/// the configuration in effect enables shared memory. Call before the first DDS entity.
bool ensure_dds_config(DdsConfig fallback);

}  // namespace myoflow::runtime
