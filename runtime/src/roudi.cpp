#include "myoflow/runtime/roudi.hpp"

#include <grp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::runtime {

namespace {

// Connects a datagram socket to /tmp/roudi, which RouDi binds: 0 if it answers, else the errno
// (ECONNREFUSED/ENOENT: nobody bound; EACCES: RouDi runs under a group this user is not in).
int probe_roudi() noexcept {
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return errno;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, "/tmp/roudi", sizeof addr.sun_path - 1);
  const int result = connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0 ? 0 : errno;
  close(fd);
  return result;
}

}  // namespace

bool roudi_running() noexcept { return probe_roudi() == 0; }

bool roudi_denied() noexcept { return probe_roudi() == EACCES; }

std::uint64_t roudi_identity() noexcept {
  struct stat st {};
  if (::stat("/tmp/roudi", &st) != 0) return 0;
  const std::uint64_t id = (static_cast<std::uint64_t>(st.st_dev) << 40) ^ static_cast<std::uint64_t>(st.st_ino);
  // stat before and after the probe: a RouDi that replaced the socket in between is not ours either.
  if (!roudi_running()) return 0;
  struct stat again {};
  if (::stat("/tmp/roudi", &again) != 0 || again.st_ino != st.st_ino || again.st_dev != st.st_dev) return 0;
  return id == 0 ? 1 : id;
}

Roudi Roudi::start(const std::vector<Mempool>& pools, const std::string& work_dir, double timeout_s,
                   const std::string& group) {
  std::vector<std::string> argv = {"iox-roudi"};
  if (!group.empty()) {
    const struct group* gr = getgrnam(group.c_str());
    if (gr == nullptr)
      throw Error(Exit::usage, "settings.shm_group: group '{}' does not exist; create it (groupadd {}) and add the users "
                  "that run graphs to it (usermod -aG {} <user>), or leave shm_group out", group, group, group);
    if (geteuid() == 0)
      argv = {"setpriv", fmt::format("--regid={}", gr->gr_gid), "--clear-groups", "iox-roudi"};
    else if (getegid() != gr->gr_gid)
      throw Error(Exit::usage, "settings.shm_group: RouDi must run with group '{}' as its group, and this process's group "
                  "is {}; launch under it (sg {} -c 'myoflow launch ...') or start RouDi as a service with Group={}",
                  group, getegid(), group, group);
  }
  if (roudi_running())
    throw Error(Exit::unavailable,
                "a RouDi already runs on this machine (/tmp/roudi answers); use it, or stop it first");
  const std::string toml = work_dir + "/roudi.toml";
  {
    std::ofstream out(toml);
    out << render_roudi_toml(pools, group);
    if (!out) throw Error(Exit::unavailable, "cannot write {}", toml);
  }
  Roudi r;
  r.log_path_ = work_dir + "/roudi.log";
  argv.insert(argv.end(), {"-c", toml, "-l", "warning"});
  r.process_ = ChildProcess::spawn(argv, {{}, r.log_path_, r.log_path_});
  const std::int64_t deadline = now_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (now_ns() < deadline) {
    if (read_file(r.log_path_).find("RouDi is ready for clients") != std::string::npos) {
      setenv("MYOFLOW_IOX_MAX_CHUNK_BYTES", std::to_string(pools.back().size).c_str(), 1);
      log::debug("RouDi {} is ready ({} pools, largest chunk {} B)", r.process_.pid(), pools.size(),
                 pools.back().size);
      return r;
    }
    if (auto code = r.process_.wait(0))
      throw Error(Exit::unavailable, "iox-roudi exited with {} before it was ready; its log:\n{}", *code,
                  read_file(r.log_path_));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  throw Error(Exit::unavailable, "iox-roudi was not ready after {} s; its log:\n{}", timeout_s,
              read_file(r.log_path_));
}

void Roudi::stop(bool settle) noexcept {
  if (!process_.running()) return;
  if (settle) std::this_thread::sleep_for(std::chrono::seconds(2));
  try {
    const int code = process_.stop(10);
    if (code != 0) log::warn("RouDi exited with {}; its log is {}", code, log_path_);
  } catch (...) {
  }
}

void Roudi::kill() noexcept {
  if (process_.pid() > 0) process_.stop(0);
}

}  // namespace myoflow::runtime
