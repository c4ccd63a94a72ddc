#include "myoflow/runtime/scheduling.hpp"

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::runtime {
namespace {

// Every thread of pid as it is now (0: this process).
std::vector<pid_t> threads_of(pid_t pid) {
  std::vector<pid_t> tids;
  std::error_code ec;
  const std::string dir = pid == 0 ? "/proc/self/task" : fmt::format("/proc/{}/task", pid);
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    pid_t tid = 0;
    const auto [end, err] = std::from_chars(name.data(), name.data() + name.size(), tid);
    if (err == std::errc{} && end == name.data() + name.size()) tids.push_back(tid);
  }
  if (tids.empty()) tids.push_back(pid);  // no /proc: the main thread at least
  return tids;
}

}  // namespace

std::vector<ParamSpec> scheduling_params() {
  return {
      ParamSpec::choice("sched.policy", "inherit",
                        {{"inherit", "as the process was started (the launcher's class and nice value)"},
                         {"other", "SCHED_OTHER with sched.nice"},
                         {"fifo", "SCHED_FIFO at sched.priority: before every normal process (falls back to sched.nice "
                                  "where not allowed)"}},
                        "scheduling class of every thread of this process"),
      ParamSpec::integer("sched.priority", 10, Range::closed(1, 99), "SCHED_FIFO priority (sched.policy=fifo)"),
      ParamSpec::integer("sched.nice", 0, Range::closed(-20, 19),
                         "nice value for sched.policy=other, and the fallback of a refused fifo"),
      {"sched.cpus", "", "CPUs this process may run on, e.g. 1 or 0,2-3; empty: any"},
  };
}

std::vector<int> parse_cpu_list(std::string_view text, std::string_view what) {
  std::vector<int> cpus;
  if (text.empty()) return cpus;
  for (std::size_t at = 0; at <= text.size();) {  // every item, an empty one after a trailing comma too
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string_view item = text.substr(at, comma - at);
    const std::size_t dash = item.find('-');
    int lo = -1, hi = -1;
    const auto number = [](std::string_view s, int& v) {
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      return !s.empty() && ec == std::errc{} && end == s.data() + s.size() && v >= 0;
    };
    const bool ok = dash == std::string_view::npos ? number(item, lo) && number(item, hi)
                                                   : number(item.substr(0, dash), lo) && number(item.substr(dash + 1), hi);
    if (!ok || hi < lo || hi >= CPU_SETSIZE)
      throw Error(Exit::usage, "{}: '{}' is not a CPU list; write CPU numbers and ranges, e.g. 1 or 0,2-3", what, text);
    for (int c = lo; c <= hi; ++c) cpus.push_back(c);
    at = comma + 1;
  }
  return cpus;
}

Scheduling scheduling_from(const Params& p) {
  Scheduling s;
  const std::string& policy = p.str("sched.policy");
  s.policy = policy == "fifo"    ? Scheduling::Policy::fifo
             : policy == "other" ? Scheduling::Policy::other
                                 : Scheduling::Policy::inherit;
  s.priority = static_cast<int>(p.integer("sched.priority"));
  s.nice = static_cast<int>(p.integer("sched.nice"));
  s.cpus = parse_cpu_list(p.str("sched.cpus"), "sched.cpus");
  const long online = sysconf(_SC_NPROCESSORS_CONF);
  for (int c : s.cpus)
    if (c >= online)
      throw Error(Exit::usage, "sched.cpus={}: this machine has CPUs 0 to {}", p.str("sched.cpus"), online - 1);
  return s;
}

SchedulingResult apply_scheduling(pid_t pid, const Scheduling& s) {
  SchedulingResult r;
  std::vector<std::string> applied, refused;
  const std::vector<pid_t> tids = threads_of(pid);
  if (!s.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : s.cpus) CPU_SET(c, &set);
    int failed = 0;
    for (pid_t t : tids) failed += sched_setaffinity(t, sizeof set, &set) != 0 ? 1 : 0;
    if (failed == 0)
      applied.push_back(fmt::format("CPUs {}", fmt::join(s.cpus, ",")));
    else
      refused.push_back(fmt::format("CPUs {} refused ({}): any CPU", fmt::join(s.cpus, ","), std::strerror(errno)));
  }
  const auto set_nice = [&](int nice) {
    for (pid_t t : tids)
      if (setpriority(PRIO_PROCESS, static_cast<id_t>(t), nice) != 0) return false;
    return true;
  };
  if (s.policy == Scheduling::Policy::fifo) {
    sched_param sp{};
    sp.sched_priority = s.priority;
    bool ok = true;
    for (pid_t t : tids) ok = ok && sched_setscheduler(t, SCHED_FIFO, &sp) == 0;
    if (ok) {
      applied.push_back(fmt::format("SCHED_FIFO priority {}", s.priority));
    } else {
      const std::string why = std::strerror(errno);
      sched_param none{};
      for (pid_t t : tids) (void)sched_setscheduler(t, SCHED_OTHER, &none);  // all threads alike, not some
      if (s.nice != 0 && set_nice(s.nice)) {
        applied.push_back(fmt::format("SCHED_OTHER nice {}", s.nice));
        refused.push_back(fmt::format("SCHED_FIFO priority {} refused ({}; it needs CAP_SYS_NICE or RLIMIT_RTPRIO): "
                                      "nice {} instead", s.priority, why, s.nice));
      } else {
        refused.push_back(fmt::format("SCHED_FIFO priority {} refused ({}; it needs CAP_SYS_NICE or RLIMIT_RTPRIO){}",
                                      s.priority, why, s.nice != 0 ? fmt::format(", and nice {} too", s.nice) : ""));
      }
    }
  } else if (s.policy == Scheduling::Policy::other) {
    sched_param none{};
    for (pid_t t : tids) (void)sched_setscheduler(t, SCHED_OTHER, &none);
    if (set_nice(s.nice))
      applied.push_back(fmt::format("SCHED_OTHER nice {}", s.nice));
    else
      refused.push_back(fmt::format("nice {} refused ({}; a negative nice needs CAP_SYS_NICE or RLIMIT_NICE)", s.nice,
                                    std::strerror(errno)));
  }
  r.applied = fmt::format("{}", fmt::join(applied, ", "));
  r.warning = fmt::format("{}", fmt::join(refused, "; "));
  return r;
}

}  // namespace myoflow::runtime
