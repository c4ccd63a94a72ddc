#pragma once
// What `myoflow launch` checks about the machine before it starts anything (after the graph
// itself checked): RouDi's shared-memory pools against the graph, /dev/shm space, the Cyclone
// DDS configuration in effect, and stale files of killed processes. Each problem is one
// message saying what is wrong, where, and what to do (docs/operating.md, Troubleshooting).
//
// Environment (documented in docs/operating.md):
//   MYOFLOW_SHM_FREE_BYTES  pretend /dev/shm has this many bytes free (tests, dry runs)
//   MYOFLOW_SHM_DIR         the folder to measure instead of /dev/shm

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "myoflow/pipeline/check.hpp"
#include "myoflow/runtime/roudi_config.hpp"

namespace myoflow::pipeline {

/// The ports of the graph that use this host's RouDi: those of nodes on `host` ("" = every
/// node of a one-host graph), iox ports always, dds ports when DDS rides shared memory.
std::vector<PortUse> local_shm_ports(const Graph& g, const CheckResult& c, const std::string& host, bool dds_shm);

/// Shared-memory chunk payload bytes a port of `type` needs: sizeof(T) for iox, sizeof(T) plus
/// Cyclone's header for dds. Throws Error(software) for a type name the schemas do not have.
std::uint64_t chunk_bytes(const std::string& type, const std::string& transport);

/// RouDi pools for a graph: one pool per chunk size its local ports need (StageStats included),
/// each with enough chunks for every writer's loans (8) and every reader's queue, twice over.
std::vector<runtime::Mempool> graph_mempools(const Graph& g, const CheckResult& c, const std::string& host, bool dds_shm);

/// The pools of a RouDi from its TOML text ([[segment.mempool]] size/count); empty if none.
std::vector<runtime::Mempool> parse_roudi_toml(const std::string& text);

/// The Cyclone DDS configuration a process started now would use.
struct DdsConfigInfo {
  std::string source;        // "CYCLONEDDS_URI=file:///x.xml", "CYCLONEDDS_URI (inline XML)", "myoflow's built-in ..."
  std::string file;          // the file, if the URI names one
  std::string xml;           // its text ("" if unreadable)
  bool readable = true;      // false: the URI names a file that cannot be read
  bool loopback_only = false;
  bool shared_memory = false;
  bool multicast = true;     // false: <AllowMulticast>false</AllowMulticast>
  std::vector<std::string> peers;  // <Peer address="..."/>
};
/// From CYCLONEDDS_URI, or myoflow's loopback shared-memory default when it is unset.
DdsConfigInfo dds_config_in_effect();

struct PreflightInput {
  const Graph* graph = nullptr;
  const CheckResult* checked = nullptr;
  std::string host;          // this host's name in settings.hosts ("" for a one-host graph)
  bool roudi_running = false;
};

struct PreflightResult {
  std::vector<std::string> notes;     // what was found, one line each (logged at info)
  std::vector<std::string> warnings;  // works, but not as well as it could
  std::vector<std::string> errors;    // each: what, where, what to do
  std::vector<runtime::Mempool> pools;       // what a RouDi started for this graph gets
  std::optional<std::uint64_t> external_max_chunk;  // the running RouDi's largest chunk, if known
  bool ok() const noexcept { return errors.empty(); }
};

/// Every check; starts and changes nothing.
PreflightResult preflight(const PreflightInput& in);

/// Bytes free in /dev/shm (or MYOFLOW_SHM_DIR), or MYOFLOW_SHM_FREE_BYTES if that is set.
std::uint64_t shm_free_bytes();

/// With no RouDi running: removes the socket and lock files that killed iceoryx processes left in
/// /tmp (myoflow_<node>_<pid>, iceoryx_rt_<pid>_<ns>, whose pid no longer runs). Returns what it removed.
std::vector<std::string> remove_stale_iceoryx_files(const std::string& tmp_dir = "/tmp");

/// With no RouDi answering and no iox-roudi process running: removes what a killed RouDi left,
/// its shared-memory segments (/dev/shm/iceoryx_mgmt, /dev/shm/<our group>) and its socket and
/// lock files (/tmp/roudi, /tmp/roudi.lock, /tmp/iox-unique-roudi.lock). A new RouDi would reuse
/// them silently; removing them first lets the launch say what an earlier crash left. Returns
/// what it removed.
std::vector<std::string> remove_stale_roudi_files(const std::string& shm_dir = "/dev/shm",
                                                  const std::string& tmp_dir = "/tmp");

}  // namespace myoflow::pipeline
