// Scheduling (runtime/scheduling.hpp): the CPU list, and what apply_scheduling does to a process
// and every thread it has. The class is changed on a child process (a sleep), never on the test.
#include "myoflow/runtime/scheduling.hpp"

#include <doctest/doctest.h>

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <thread>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

TEST_SUITE("runtime.scheduling") {

TEST_CASE("a CPU list reads numbers and ranges, and anything else is refused naming the parameter") {
  CHECK(parse_cpu_list("", "sched.cpus").empty());
  CHECK(parse_cpu_list("1", "sched.cpus") == std::vector<int>{1});
  CHECK(parse_cpu_list("0,2-4", "sched.cpus") == std::vector<int>{0, 2, 3, 4});
  for (const char* bad : {"a", "1,", "-1", "3-1", "1-", "0,,1", "99999"})
    CHECK_THROWS_WITH_AS(parse_cpu_list(bad, "sched.cpus"), doctest::Contains("sched.cpus: '"), Error);
}

TEST_CASE("apply_scheduling places every thread of a process, and says what it could not do") {
  ChildProcess child = ChildProcess::spawn({"sleep", "30"}, {});
  std::this_thread::sleep_for(std::chrono::milliseconds(50));

  Scheduling pin;
  pin.cpus = {0};  // inherit the class: only the CPUs change
  const auto pinned = apply_scheduling(child.pid(), pin);
  CHECK(pinned.warning.empty());
  CHECK(pinned.applied == "CPUs 0");
  cpu_set_t set;
  CPU_ZERO(&set);
  REQUIRE(sched_getaffinity(child.pid(), sizeof set, &set) == 0);
  CHECK(CPU_COUNT(&set) == 1);
  CHECK(CPU_ISSET(0, &set));
  CHECK(sched_getscheduler(child.pid()) == SCHED_OTHER);

  Scheduling fifo;
  fifo.policy = Scheduling::Policy::fifo;
  fifo.priority = 3;
  fifo.nice = 5;
  const auto r = apply_scheduling(child.pid(), fifo);
  if (r.warning.empty()) {  // allowed here (root, CAP_SYS_NICE or RLIMIT_RTPRIO)
    CHECK(r.applied == "SCHED_FIFO priority 3");
    CHECK(sched_getscheduler(child.pid()) == SCHED_FIFO);
  } else {  // refused: the fallback is the nice value, and the warning says why
    CHECK(r.warning.find("SCHED_FIFO priority 3 refused") != std::string::npos);
    CHECK(r.applied == "SCHED_OTHER nice 5");
    CHECK(sched_getscheduler(child.pid()) == SCHED_OTHER);
  }

  Scheduling other;
  other.policy = Scheduling::Policy::other;
  other.nice = 7;  // raising nice is always allowed
  CHECK(apply_scheduling(child.pid(), other).applied == "SCHED_OTHER nice 7");
  CHECK(sched_getscheduler(child.pid()) == SCHED_OTHER);
  CHECK(getpriority(PRIO_PROCESS, static_cast<id_t>(child.pid())) == 7);

  CHECK(apply_scheduling(child.pid(), Scheduling{}).applied.empty());  // inherit, any CPU: nothing to do
  child.stop(0);
}

}  // TEST_SUITE
