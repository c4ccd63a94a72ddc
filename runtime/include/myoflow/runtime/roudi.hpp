#pragma once
// Starting and stopping the iceoryx daemon RouDi, for the tool, the benchmarks and the tests.
// One RouDi serves one /tmp + /dev/shm namespace; a second one on the same machine aborts.

#include <cstdint>
#include <optional>
#include <string>

#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi_config.hpp"

namespace myoflow::runtime {

/// True if a RouDi answers on this machine's /tmp/roudi socket. Does not disturb it.
bool roudi_running() noexcept;

/// Which RouDi answers: the identity (device, inode) of the /tmp/roudi socket it bound, or 0 if
/// none answers. A RouDi started after another died binds a new socket, so a process can tell
/// "my RouDi is gone" (iceoryx 2.0 clients never reconnect) from "a RouDi runs".
std::uint64_t roudi_identity() noexcept;

/// True if /tmp/roudi exists but this process may not use it (EACCES: RouDi runs under a group,
/// settings.shm_group, that this user is not in).
bool roudi_denied() noexcept;

class Roudi {
 public:
  /// Writes the TOML for `pools` to work_dir, starts iox-roudi with it, and waits until it
  /// prints "RouDi is ready for clients". Sets MYOFLOW_IOX_MAX_CHUNK_BYTES in our environment
  /// so the processes we start check loans against these pools. Throws Error(unavailable) if a
  /// RouDi already runs or this one does not come up within timeout_s (its log is quoted).
  ///
  /// With a group (settings.shm_group), RouDi runs with it as its group and only its members may
  /// reach RouDi's socket and map the segments: as root RouDi is started under that group
  /// (setpriv); otherwise this process's group must already be it (`sg <group> -c ...`), else
  /// Error(usage) says so. A group that does not exist is Error(usage) too.
  static Roudi start(const std::vector<Mempool>& pools, const std::string& work_dir, double timeout_s = 10,
                     const std::string& group = "");

  Roudi() = default;
  Roudi(Roudi&&) noexcept = default;
  Roudi& operator=(Roudi&&) noexcept = default;
  ~Roudi() { stop(); }

  /// SIGTERM (RouDi then removes its segments and sockets). Waits 2 s first if asked: RouDi
  /// aborts when stopped within ~1.5 s of a client's death (iceoryx 2.0.3).
  void stop(bool settle = true) noexcept;
  /// SIGKILL and reap, for a RouDi that no longer works (RoudiWatch): one whose discovery thread
  /// is blocked would hang in its own shutdown. It leaves its segments and socket, which the
  /// next RouDi replaces.
  void kill() noexcept;
  const std::string& log_path() const noexcept { return log_path_; }
  pid_t pid() const noexcept { return process_.pid(); }  // -1 when not started here
  /// Started here and exited (killed, crashed): its exit code (128 + signal); else nullopt.
  std::optional<int> exited() noexcept { return process_.pid() > 0 ? process_.wait(0) : std::nullopt; }

 private:
  ChildProcess process_;
  std::string log_path_;
};

}  // namespace myoflow::runtime
