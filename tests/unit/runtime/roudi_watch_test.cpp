// RoudiWatch (runtime/roudi_watch.hpp), on threads of this test named as iceoryx names RouDi's
// discovery thread: one that wakes every 100 ms as RouDi's does, one blocked on a mutex as a
// wedged RouDi's is.
#include "myoflow/runtime/roudi_watch.hpp"

#include <doctest/doctest.h>

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "myoflow/runtime/clock.hpp"

using namespace myoflow::runtime;

namespace {

// Looks at the thread for 1.2 s, four times a second as the launcher does; the longest reading.
double watch_for_a_while(RoudiWatch& w) {
  double longest = 0;
  for (int i = 0; i <= 5; ++i) {
    if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(240));
    longest = std::max(longest, w.blocked_s(now_ns()));
  }
  return longest;
}

// A thread named as RouDi's discovery thread, blocked on a mutex until the end of its scope, as
// a wedged RouDi's is.
struct BlockedDiscoveryThread {
  std::mutex held;
  std::thread thread;
  BlockedDiscoveryThread() {
    held.lock();
    thread = std::thread([this] {
      pthread_setname_np(pthread_self(), "Mon+Discover");
      std::lock_guard wait_here(held);
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // named, and waiting
  }
  ~BlockedDiscoveryThread() {
    held.unlock();
    thread.join();
  }
};

}  // namespace

TEST_SUITE("runtime.roudi_watch") {

TEST_CASE("a discovery thread that wakes every 100 ms is not blocked") {
  std::atomic<bool> stop{false};
  std::thread t([&] {
    pthread_setname_np(pthread_self(), "Mon+Discover");
    while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // named
  RoudiWatch w(getpid());
  CHECK(watch_for_a_while(w) < 0.5);
  stop = true;
  t.join();
}

TEST_CASE("a discovery thread blocked on a mutex is blocked for as long as it waits") {
  BlockedDiscoveryThread blocked;
  RoudiWatch w(getpid());
  CHECK(watch_for_a_while(w) >= 1.0);
}

TEST_CASE("after a gap of more than a second between two looks the count starts again") {
  // The watcher stopped (SIGSTOP) or the machine paused: the thread may not have had its turn.
  BlockedDiscoveryThread blocked;
  RoudiWatch w(getpid());
  const std::int64_t t0 = now_ns();
  CHECK(w.blocked_s(t0) == 0);
  CHECK(w.blocked_s(t0 + 900'000'000) == doctest::Approx(0.9));
  CHECK(w.blocked_s(t0 + 3'000'000'000) == 0);
  CHECK(w.blocked_s(t0 + 3'500'000'000) == doctest::Approx(0.5));
}

TEST_CASE("without such a thread, or without a process, nothing is blocked") {
  RoudiWatch none;
  CHECK(none.blocked_s(now_ns()) == 0);
  RoudiWatch this_process(getpid());  // no thread of this name now
  CHECK(watch_for_a_while(this_process) == 0);
}

}  // TEST_SUITE
