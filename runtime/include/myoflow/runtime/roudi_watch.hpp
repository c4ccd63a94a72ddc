#pragma once
// Whether RouDi still works: its discovery thread must keep waking.
//
// iceoryx 2.0.3's RouDi runs discovery and the removal of dead clients on one thread
// ("Mon+Discover"), which sleeps 100 ms between rounds. The mutexes of a port live in shared
// memory and are not robust: a client killed while it held one (SIGKILL in the middle of a
// publish) leaves it locked for good. When RouDi then removes that client it blocks on the mutex,
// and from then on no port connects, no dead client is removed, and every publisher that
// delivers to a queue the dead one held blocks as well. RouDi neither exits nor answers, so only
// its threads show it: the discovery thread asleep in the kernel without a single wake-up for
// seconds, where a healthy one wakes ten times a second.

#include <sys/types.h>

#include <cstdint>

namespace myoflow::runtime {

class RoudiWatch {
 public:
  RoudiWatch() = default;
  explicit RoudiWatch(pid_t roudi) noexcept : pid_(roudi) {}

  /// Seconds the discovery thread has been asleep without waking, at now_ns (CLOCK_MONOTONIC);
  /// 0 while it wakes, and 0 when it cannot be found (not an iceoryx 2.0 RouDi, no /proc, gone).
  /// Call it at least once a second: after a longer gap the count starts again.
  double blocked_s(std::int64_t now_ns) noexcept;

 private:
  pid_t pid_ = -1;
  pid_t tid_ = -1;  // found on the first call
  std::uint64_t switches_ = 0;
  std::int64_t since_ns_ = 0;  // when switches_ last changed, or the thread last ran
  std::int64_t last_look_ns_ = 0;
};

}  // namespace myoflow::runtime
