#include "gemm.hpp"

#include "myoflow/model/threads.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

namespace myoflow::model::detail {

void gemm_portable(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                   std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  for (std::size_t i = 0; i < m; ++i) {
    float* ci = c + i * ldc;  // [n]
    for (std::size_t j = 0; j < n; ++j) ci[j] = 0.0f;
    const float* ai = a + i * lda;
    for (std::size_t p = 0; p < k; ++p) {  // k in order for every element: the determinism contract
      const float av = ai[p];
      const float* bp = b + p * ldb;
      for (std::size_t j = 0; j < n; ++j) ci[j] += av * bp[j];
    }
    if (bias != nullptr)
      for (std::size_t j = 0; j < n; ++j) ci[j] += bias[j];
  }
}

namespace {
bool cpu_has_avx2_fma() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}
bool cpu_has_avx512f() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}
// MYOFLOW_GEMM=avx2|portable picks a narrower kernel than the CPU allows (benchmarks, checks).
bool allowed(const char* kernel) noexcept {
  const char* want = std::getenv("MYOFLOW_GEMM");
  if (want == nullptr || *want == '\0') return true;
  if (std::strcmp(want, "portable") == 0) return false;
  return std::strcmp(want, "avx2") == 0 ? std::strcmp(kernel, "avx2") == 0 : true;
}
const bool k_avx512 = cpu_has_avx512f() && allowed("avx512");
const bool k_avx2 = cpu_has_avx2_fma() && allowed("avx2");
}  // namespace

GemmFn kernel() noexcept { return k_avx512 ? &gemm_avx512 : k_avx2 ? &gemm_avx2 : &gemm_portable; }

// Large products (training batches, not batch-1 inference) are split by rows over two threads:
// the caller does the top half, one helper thread the bottom half. Every element is still one
// kernel call's FMA chain, so the result does not depend on the split or the thread count.
// MYOFLOW_THREADS=1 keeps everything on the calling thread. The helper is started on the first
// large product and sleeps on a condition variable between products; no allocation per product.
// It takes the scheduling class and nice value of the thread whose half it runs, so that the
// adapt stage's idle-class worker never gets a helper at the live path's priority (the first
// large product may have come from another thread).
class RowSplitter {
 public:
  static RowSplitter& instance() {
    static RowSplitter s;
    return s;
  }
  bool enabled() const noexcept { return enabled_.load(std::memory_order_relaxed); }
  void enable(bool on) noexcept { enabled_.store(on && std::thread::hardware_concurrency() >= 2, std::memory_order_relaxed); }
  /// Runs rows [0, m) of the product, the bottom part on the helper. False (nothing run) when
  /// another thread is using the helper.
  bool run(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
           std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
    std::unique_lock busy(use_, std::try_to_lock);
    if (!busy.owns_lock()) return false;
    const std::size_t top = (m / 2 + 5) / 6 * 6;  // whole 6-row tiles on the caller's side
    {
      std::lock_guard lock(mu_);
      if (!started_) {
        try {
          helper_ = std::thread([this] { loop(); });
        } catch (...) {
          return false;  // no thread to be had: the caller runs it alone
        }
        started_ = true;
      }
      job_ = {m - top, n, k, a + top * lda, lda, b, ldb, bias, c + top * ldc, ldc, sched_getscheduler(0),
              getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()))};
      pending_ = true;
    }
    cv_.notify_one();
    kernel()(top, n, k, a, lda, b, ldb, bias, c, ldc);
    std::unique_lock lock(mu_);
    done_cv_.wait(lock, [this] { return !pending_; });
    return true;
  }
  ~RowSplitter() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_one();
    if (helper_.joinable()) helper_.join();
  }

 private:
  struct Job {
    std::size_t m = 0, n = 0, k = 0;
    const float* a = nullptr;
    std::size_t lda = 0;
    const float* b = nullptr;
    std::size_t ldb = 0;
    const float* bias = nullptr;
    float* c = nullptr;
    std::size_t ldc = 0;
    int policy = SCHED_OTHER, nice = 0;  // the caller's
  };
  RowSplitter() {
    const char* env = std::getenv("MYOFLOW_THREADS");
    enable(!(env != nullptr && std::strcmp(env, "1") == 0));
  }
  void loop() {
    pthread_setname_np(pthread_self(), "myoflow-gemm");  // findable in top, ps -L and /proc
    policy_ = sched_getscheduler(0);  // what it inherited from the thread that started it
    nice_ = getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()));
    std::unique_lock lock(mu_);
    for (;;) {
      cv_.wait(lock, [this] { return pending_ || stop_; });
      if (stop_) return;
      const Job j = job_;
      lock.unlock();
      if (j.policy != policy_ || j.nice != nice_) {
        // Best effort: an unprivileged thread cannot raise its priority again, and then stays lower.
        sched_param none{};
        if (j.policy >= 0) (void)sched_setscheduler(0, j.policy, &none);
        (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), j.nice);
        policy_ = j.policy;
        nice_ = j.nice;
      }
      kernel()(j.m, j.n, j.k, j.a, j.lda, j.b, j.ldb, j.bias, j.c, j.ldc);
      lock.lock();
      pending_ = false;
      done_cv_.notify_one();
    }
  }

  std::atomic<bool> enabled_{false};
  int policy_ = SCHED_OTHER, nice_ = 0;  // the helper's own, as last set (its thread only)
  bool started_ = false, pending_ = false, stop_ = false;
  Job job_;
  std::mutex use_, mu_;
  std::condition_variable cv_, done_cv_;
  std::thread helper_;
};

// About 1 ms of work. Below it, waking the helper (tens of µs on a VM, a dozen products per
// training step) cost more than it saved: the TSD DNN's batch-128 products (~10 M multiply-adds)
// ran 25 % slower split than whole; the ConvNet's (20-80 M) run 1.3x faster split.
constexpr double k_split_macs = 1 << 24;

void gemm_dispatch(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                   std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  if (m >= 24 && static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k) >= k_split_macs) {
    RowSplitter& s = RowSplitter::instance();
    if (s.enabled() && s.run(m, n, k, a, lda, b, ldb, bias, c, ldc)) return;
  }
  kernel()(m, n, k, a, lda, b, ldb, bias, c, ldc);
}

GemmFn gemm() noexcept { return &gemm_dispatch; }
const char* gemm_name() noexcept { return k_avx512 ? "avx512f" : k_avx2 ? "avx2-fma" : "portable"; }

}  // namespace myoflow::model::detail

namespace myoflow::model {

void set_threads(int n) noexcept { detail::RowSplitter::instance().enable(n >= 2); }
int threads() noexcept { return detail::RowSplitter::instance().enabled() ? 2 : 1; }

}  // namespace myoflow::model
