#include "myoflow/runtime/process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include <fmt/format.h>

extern char** environ;

namespace myoflow::runtime {
namespace {
int decode(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }
}  // namespace

ChildProcess ChildProcess::spawn(const std::vector<std::string>& argv, const Options& opts) {
  if (argv.empty()) throw Error(Exit::software, "ChildProcess::spawn: empty command");
  std::map<std::string, std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    std::string kv(*e);
    const auto eq = kv.find('=');
    if (eq != std::string::npos) env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  for (const auto& [k, v] : opts.env) env[k] = v;
  if (opts.ready_pipe) env.insert_or_assign("MYOFLOW_READY_FD", std::string(1, '3'));
  std::vector<std::string> env_strings;
  for (const auto& [k, v] : env) env_strings.push_back(fmt::format("{}={}", k, v));
  std::vector<char*> envp, args;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> argv_copy = argv;
  for (auto& s : argv_copy) args.push_back(s.data());
  args.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  int ready[2] = {-1, -1};
  if (opts.ready_pipe) {
    if (pipe2(ready, O_CLOEXEC) != 0) throw Error(Exit::software, "pipe: {}", std::strerror(errno));
    posix_spawn_file_actions_adddup2(&fa, ready[1], 3);  // dup2 clears O_CLOEXEC on fd 3
  }
  const int flags = O_WRONLY | O_CREAT | O_APPEND | (opts.append ? 0 : O_TRUNC);
  if (!opts.stdout_path.empty()) posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, opts.stdout_path.c_str(), flags, 0644);
  if (!opts.stderr_path.empty()) posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, opts.stderr_path.c_str(), flags, 0644);
  // Nothing else crosses: a descriptor the parent opened without O_CLOEXEC (a library's socket,
  // the web monitor's connections) would otherwise live on in every node.
  posix_spawn_file_actions_addclosefrom_np(&fa, opts.ready_pipe ? 4 : 3);
  // The child must not inherit a blocked signal mask (our nodes block SIGINT/SIGTERM in every thread).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, &attr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (ready[1] >= 0) close(ready[1]);
  if (rc != 0) {
    if (ready[0] >= 0) close(ready[0]);
    throw Error(Exit::unavailable, "cannot start '{}': {}", argv[0], std::strerror(rc));
  }
  ChildProcess c;
  c.pid_ = pid;
  c.ready_fd_ = ready[0];
  return c;
}

ChildProcess& ChildProcess::operator=(ChildProcess&& o) noexcept {
  if (this != &o) {
    if (pid_ > 0 && !status_) stop(0);
    if (ready_fd_ >= 0) close(ready_fd_);
    pid_ = std::exchange(o.pid_, -1);
    status_ = o.status_;
    ready_fd_ = std::exchange(o.ready_fd_, -1);
  }
  return *this;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !status_) stop(0);
  if (ready_fd_ >= 0) close(ready_fd_);
}

bool ChildProcess::wait_ready(double timeout_s) {
  if (ready_fd_ < 0) return false;
  pollfd p{ready_fd_, POLLIN, 0};
  const int n = poll(&p, 1, static_cast<int>(timeout_s * 1000));
  if (n <= 0) return false;
  char buf[16];
  const ssize_t got = read(ready_fd_, buf, sizeof buf);
  return got > 0;  // 0: the child closed the pipe by exiting without being ready
}

bool ChildProcess::running() { return pid_ > 0 && !wait(0).has_value(); }

void ChildProcess::signal(int sig) noexcept {
  if (pid_ > 0 && !status_) ::kill(pid_, sig);
}

std::optional<int> ChildProcess::wait(double timeout_s) {
  if (status_ || pid_ <= 0) return status_;
  const std::int64_t deadline = now_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  for (;;) {
    int st = 0;
    const pid_t r = waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      status_ = decode(st);
      return status_;
    }
    if (r < 0 && errno != EINTR) {
      status_ = 255;
      return status_;
    }
    if (now_ns() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

int ChildProcess::stop(double grace_s) {
  if (pid_ <= 0) return 0;
  if (status_) return *status_;
  if (grace_s > 0) {
    signal(SIGTERM);
    if (auto s = wait(grace_s)) return *s;
  }
  signal(SIGKILL);
  int st = 0;
  while (waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
  }
  status_ = decode(st);
  return *status_;
}

std::string executable_dir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw Error(Exit::software, "cannot read /proc/self/exe: {}", std::strerror(errno));
  std::string p(buf, static_cast<std::size_t>(n));
  return p.substr(0, p.rfind('/'));
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(Exit::data, "cannot read {}: {}", path, std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(in, text);
  const auto close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return 0;
  std::istringstream fields(text.substr(close + 2));
  std::string f;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> f; ++i)
    if (i == 14 || i == 15) ticks += std::stod(f);  // utime, stime
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

}  // namespace myoflow::runtime
