#pragma once
// A child process we started and must reap: used by the tool, the benchmarks and the tests.
// Destruction kills (SIGKILL) and reaps a child that is still running, so none is left behind.

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace myoflow::runtime {

class ChildProcess {
 public:
  struct Options {
    std::vector<std::pair<std::string, std::string>> env;  // added to (or replacing in) ours
    std::string stdout_path;  // "" inherits ours
    std::string stderr_path;  // "" inherits ours
    bool append = false;      // add to the files instead of emptying them (a respawn keeps the log of its death)
    bool ready_pipe = false;  // child gets MYOFLOW_READY_FD=3, the write end of a pipe (Node::ready)
  };
  /// Starts argv[0] (a path, or a name looked up in PATH). Throws Error if it cannot start.
  static ChildProcess spawn(const std::vector<std::string>& argv, const Options& opts);

  ChildProcess() = default;
  ChildProcess(ChildProcess&& o) noexcept
      : pid_(std::exchange(o.pid_, -1)), status_(o.status_), ready_fd_(std::exchange(o.ready_fd_, -1)) {}
  ChildProcess& operator=(ChildProcess&& o) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();

  pid_t pid() const noexcept { return pid_; }
  bool running();
  void signal(int sig) noexcept;
  /// Waits up to timeout_s; the exit code (128 + signal if killed), or nullopt if still running.
  std::optional<int> wait(double timeout_s);
  /// With ready_pipe: waits up to timeout_s for the child's "ready"; false on timeout or exit.
  bool wait_ready(double timeout_s);
  /// SIGTERM, then SIGKILL after grace_s; returns the exit code.
  int stop(double grace_s);

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  int ready_fd_ = -1;  // read end of the ready pipe
};

/// CPU seconds (user + system, every thread) a live process has used so far, from
/// /proc/<pid>/stat; 0 if it is gone.
double cpu_seconds(pid_t pid);

/// The folder of the running executable (where the build puts every myoflow binary).
std::string executable_dir();
std::string read_file(const std::string& path);  // throws Error if unreadable

}  // namespace myoflow::runtime
