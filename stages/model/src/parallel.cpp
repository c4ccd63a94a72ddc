#include "parallel.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#include "myoflow/model/threads.hpp"

namespace myoflow::model::detail {
namespace {

class Helper {
 public:
  static Helper& instance() {
    static Helper h;
    return h;
  }
  bool enabled() const noexcept { return enabled_.load(std::memory_order_relaxed); }
  void enable(bool on) noexcept {
    enabled_.store(on && std::thread::hardware_concurrency() >= 2, std::memory_order_relaxed);
  }

  bool run(std::size_t n, std::size_t at, RangeFn fn, const void* ctx) noexcept {
    if (!enabled()) return false;
    bool idle = false;
    if (!busy_.compare_exchange_strong(idle, true, std::memory_order_acquire)) return false;  // in use, or nested
    std::uint64_t seq = 0;
    {
      std::lock_guard lock(mu_);
      if (!started_) {
        try {
          thread_ = std::thread([this] { loop(); });
        } catch (...) {
          busy_.store(false, std::memory_order_release);
          return false;  // no thread to be had: the caller runs it alone
        }
        started_ = true;
      }
      job_ = {fn, ctx, at, n, sched_getscheduler(0), getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()))};
      seq = posted_.load(std::memory_order_relaxed) + 1;
      posted_.store(seq, std::memory_order_release);
    }
    cv_.notify_one();  // no system call when the helper is still spinning
    fn(ctx, 0, at);
    if (!spin_until([&] { return finished_.load(std::memory_order_acquire) == seq; })) {
      std::unique_lock lock(mu_);
      done_cv_.wait(lock, [&] { return finished_.load(std::memory_order_acquire) == seq; });
    }
    busy_.store(false, std::memory_order_release);
    return true;
  }

  ~Helper() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_one();
    if (thread_.joinable()) thread_.join();
  }

 private:
  struct Job {
    RangeFn fn = nullptr;
    const void* ctx = nullptr;
    std::size_t begin = 0, end = 0;
    int policy = SCHED_OTHER, nice = 0;  // the caller's
  };

  // A training step splits a dozen loops, with a few µs of serial work between them. Sleeping
  // on the condition variable after each costs a futex wake-up on both sides (tens of µs on a
  // VM, a tenth of a ConvNet step), so both sides first spin for a bounded time, as OpenMP
  // runtimes do. The helper spins at its caller's priority; the adapt trainer's is SCHED_IDLE,
  // so its spin only takes time no other thread wants.
  static constexpr auto k_spin = std::chrono::microseconds(100);
  template <class Done>
  static bool spin_until(const Done& done) noexcept {
    const auto until = std::chrono::steady_clock::now() + k_spin;
    for (unsigned i = 0;; ++i) {
      if (done()) return true;
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();  // let the other hyperthread run; no effect on the result
#endif
      if ((i & 63) == 63 && std::chrono::steady_clock::now() > until) return done();
    }
  }

  Helper() {
    const char* env = std::getenv("MYOFLOW_THREADS");
    enable(!(env != nullptr && std::strcmp(env, "1") == 0));
  }

  void loop() {
    pthread_setname_np(pthread_self(), "myoflow-gemm");  // findable in top, ps -L and /proc
    policy_ = sched_getscheduler(0);  // what it inherited from the thread that started it
    nice_ = getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()));
    std::uint64_t last = 0;
    for (;;) {
      const auto posted = [&] { return posted_.load(std::memory_order_acquire) != last; };
      if (!spin_until(posted)) {
        std::unique_lock lock(mu_);
        cv_.wait(lock, [&] { return posted() || stop_; });
        if (stop_) return;
      }
      last = posted_.load(std::memory_order_acquire);
      const Job j = job_;
      if (j.policy != policy_ || j.nice != nice_) {
        // Best effort: an unprivileged thread cannot raise its priority again, and then stays lower.
        sched_param none{};
        if (j.policy >= 0) (void)sched_setscheduler(0, j.policy, &none);
        (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), j.nice);
        policy_ = j.policy;
        nice_ = j.nice;
      }
      j.fn(j.ctx, j.begin, j.end);
      finished_.store(last, std::memory_order_release);
      { std::lock_guard lock(mu_); }  // a caller between its check and its wait sees the store or the notify
      done_cv_.notify_one();
    }
  }

  std::atomic<bool> enabled_{false}, busy_{false};
  std::atomic<std::uint64_t> posted_{0}, finished_{0};  // sequence numbers of the jobs
  int policy_ = SCHED_OTHER, nice_ = 0;  // the helper's own, as last set (its thread only)
  bool started_ = false, stop_ = false;
  Job job_;
  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  std::thread thread_;
};

}  // namespace

bool split_on_helper(std::size_t n, std::size_t at, RangeFn fn, const void* ctx) noexcept {
  return Helper::instance().run(n, at, fn, ctx);
}

}  // namespace myoflow::model::detail

namespace myoflow::model {

void set_threads(int n) noexcept { detail::Helper::instance().enable(n >= 2); }
int threads() noexcept { return detail::Helper::instance().enabled() ? 2 : 1; }

}  // namespace myoflow::model
