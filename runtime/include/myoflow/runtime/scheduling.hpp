#pragma once
// Where and how urgently a process runs: its scheduling class, real-time priority, nice value
// and CPUs. Every node takes these as parameters (sched.policy, sched.priority, sched.nice,
// sched.cpus) and applies them to itself before any thread exists, so that its transport's
// threads (iceoryx, Cyclone) inherit them; the launcher applies the same to RouDi, whose threads
// already run, thread by thread.
//
// A class or a nice value the system refuses (SCHED_FIFO needs CAP_SYS_NICE or an RLIMIT_RTPRIO
// at least the priority; a negative nice needs CAP_SYS_NICE or RLIMIT_NICE) is not fatal: the
// process falls back to the next thing it may do (fifo -> nice -> as it was) and says so in one
// warning. A CPU list naming a CPU this machine lacks is a usage error.

#include <sys/types.h>

#include <string>
#include <string_view>
#include <vector>

#include "myoflow/runtime/params.hpp"

namespace myoflow::runtime {

struct Scheduling {
  enum class Policy { inherit, other, fifo };  // inherit: leave class and nice as started
  Policy policy = Policy::inherit;
  int priority = 10;       // SCHED_FIFO priority, 1..99; unused for other
  int nice = 0;            // -20..19; for other, and the fallback of a refused fifo
  std::vector<int> cpus;   // empty: any CPU
};

/// The four node parameters (defaults: inherit, 10, 0, any CPU).
std::vector<ParamSpec> scheduling_params();
/// Reads them. Throws Error(usage) for a malformed CPU list or a CPU the machine does not have.
Scheduling scheduling_from(const Params& p);

/// "0,2-3" -> {0, 2, 3}; "" -> {}. Throws Error(usage) naming `what` for anything else.
std::vector<int> parse_cpu_list(std::string_view text, std::string_view what);

/// What apply_scheduling could do: applied() is the one-line summary ("SCHED_FIFO 10 on CPUs
/// 1"), warning is "" or why part of the request was refused and what ran instead.
struct SchedulingResult {
  std::string applied, warning;
};

/// Applies s to every thread of process pid (0: this process, every thread it has now).
SchedulingResult apply_scheduling(pid_t pid, const Scheduling& s);

}  // namespace myoflow::runtime
