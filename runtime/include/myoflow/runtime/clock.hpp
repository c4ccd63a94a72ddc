#pragma once
// Time as every trace stamps it: CLOCK_MONOTONIC nanoseconds of the local host.
// Traces from different hosts need an offset between their clocks (TraceEntry::host_id); that
// estimate lives with the multi-host transport, not here.

#include <cstdint>
#include <ctime>

namespace myoflow::runtime {

inline std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

/// CPU time (user + system, every thread) this process has used so far; 0 if the clock fails.
inline std::int64_t process_cpu_ns() noexcept {
  timespec ts{};
  if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return 0;
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

/// Sleeps until an absolute CLOCK_MONOTONIC time; returns early only on a signal.
inline void sleep_until_ns(std::int64_t t_ns) noexcept {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

}  // namespace myoflow::runtime
