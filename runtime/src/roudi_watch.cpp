#include "myoflow/runtime/roudi_watch.hpp"

#include <dirent.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace myoflow::runtime {
namespace {

constexpr const char* discovery_thread = "Mon+Discover";  // iceoryx 2.0's name for it

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

pid_t find_thread(pid_t pid) {
  const std::string dir = "/proc/" + std::to_string(pid) + "/task";
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return -1;
  pid_t found = -1;
  while (const dirent* e = readdir(d)) {
    if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
    if (first_line(dir + "/" + e->d_name + "/comm") == discovery_thread) {
      found = static_cast<pid_t>(std::atoi(e->d_name));
      break;
    }
  }
  closedir(d);
  return found;
}

// The thread's state letter and its context switches (voluntary + involuntary), from
// /proc/<pid>/task/<tid>/status; false if it is gone.
bool read_thread(pid_t pid, pid_t tid, char& state, std::uint64_t& switches) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(tid) + "/status");
  if (!in) return false;
  std::string line;
  bool have_state = false;
  switches = 0;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "State:") {
      words >> state;
      have_state = true;
    } else if (key == "voluntary_ctxt_switches:" || key == "nonvoluntary_ctxt_switches:") {
      std::uint64_t n = 0;
      words >> n;
      switches += n;
    }
  }
  return have_state;
}

}  // namespace

double RoudiWatch::blocked_s(std::int64_t now_ns) noexcept {
  if (pid_ <= 0) return 0;
  try {
    if (tid_ <= 0) {
      tid_ = find_thread(pid_);
      if (tid_ <= 0) return 0;
      since_ns_ = now_ns;
    }
    // A gap between two looks (the watcher stopped, or the whole machine paused) is no evidence:
    // the thread may not have had its turn yet since the watcher came back.
    if (now_ns - last_look_ns_ > 1'000'000'000) since_ns_ = now_ns;
    last_look_ns_ = now_ns;
    char state = '?';
    std::uint64_t switches = 0;
    if (!read_thread(pid_, tid_, state, switches)) return 0;
    // Asleep (S) or in an uninterruptible wait (D) without a switch since the last look: still
    // blocked. Running, stopped by a signal or a debugger, or switched: not blocked now.
    if (switches != switches_ || (state != 'S' && state != 'D')) {
      switches_ = switches;
      since_ns_ = now_ns;
      return 0;
    }
    return static_cast<double>(now_ns - since_ns_) / 1e9;
  } catch (...) {
    return 0;
  }
}

}  // namespace myoflow::runtime
