#pragma once
// Internals shared by transport.cpp, iox_port.cpp and dds_port.cpp. Not installed.

#include <dds/dds.h>

#include "iox_c.hpp"

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>

#include "myoflow/runtime/transport.hpp"

namespace myoflow::runtime {

struct Transport::Impl {
  Options opts;
  bool iox = false;  // iceoryx runtime initialised
  std::uint64_t roudi_id = 0;  // roudi_identity() of the RouDi we registered with
  int blocking_publishers = 0;  // iox publishers with overflow=block
  iox_ws_storage_t ws_storage{};
  iox_ws_t ws = nullptr;
  iox_user_trigger_storage_t trigger_storage{};
  iox_user_trigger_t trigger = nullptr;

  dds_entity_t participant = 0;  // created with the first DDS port
  bool dds_shm_configured = false;
  dds_entity_t dds_ws = 0;       // DDS waitset, when the process has no iceoryx
  dds_entity_t dds_guard = 0;
  std::once_flag dds_once;

  std::mutex idle_mutex;  // wait() of a process with neither iceoryx nor a DDS waitset
  std::condition_variable idle_cv;
  bool idle_woken = false;

  dds_entity_t dds_participant();  // creates it on first use; throws Error
};

std::unique_ptr<detail::PublisherPort> make_iox_publisher(Transport::Impl& t, const TypeInfo& type,
                                                          const PortConfig& cfg, PortCounters& c);
std::unique_ptr<detail::SubscriberPort> make_iox_subscriber(Transport::Impl& t, const TypeInfo& type,
                                                            const PortConfig& cfg, PortCounters& c);
std::unique_ptr<detail::PublisherPort> make_dds_publisher(Transport::Impl& t, const TypeInfo& type,
                                                          const PortConfig& cfg, PortCounters& c);
std::unique_ptr<detail::SubscriberPort> make_dds_subscriber(Transport::Impl& t, const TypeInfo& type,
                                                            const PortConfig& cfg, PortCounters& c);

/// Throws Error(Exit::config) if `bytes` would not fit the largest RouDi chunk.
void check_fits_pools(const TypeInfo& type, const PortConfig& cfg, std::uint64_t bytes, const char* what);

}  // namespace myoflow::runtime
