#pragma once
// FFTW (double precision) for the feature sets: one process-wide lock for the planner, and a
// batch of equal-length real-to-complex DFTs planned once on buffers it owns.
//
// FFTW's planner (plan creation and destruction, wisdom) is not thread-safe; only fftw_execute*
// is. Every fftw_plan_* and fftw_destroy_plan in myoflow therefore runs under
// fftw_planner_mutex(), which is one object for the whole process (an inline function's local
// static). Internal to myoflow::features; any other code in the process that plans with FFTW
// must take the same lock.

#include <fftw3.h>

#include <cstdint>
#include <mutex>

namespace myoflow::features::detail {

/// The lock around FFTW's planner. Never destroyed (intentionally leaked), so a plan destroyed
/// during static destruction still finds it.
inline std::mutex& fftw_planner_mutex() noexcept {
  static std::mutex* const m = new std::mutex;
  return *m;
}

/// `count` real-to-complex DFTs of `length` points each, one plan (FFTW_ESTIMATE: no timing
/// runs, so the same algorithm and the same rounding on every run and machine load).
/// The buffers are FFTW-aligned and owned here; execute() runs the new-array API on them.
/// Construction and destruction take the planner lock; execute() neither locks nor allocates.
/// Not thread-safe per instance (one shared input/output buffer); instances are independent.
class RealDftBatch {
 public:
  RealDftBatch(std::uint32_t length, std::uint32_t count);  // throws Error
  ~RealDftBatch();
  RealDftBatch(const RealDftBatch&) = delete;
  RealDftBatch& operator=(const RealDftBatch&) = delete;

  std::uint32_t length() const noexcept { return length_; }
  std::uint32_t count() const noexcept { return count_; }
  std::uint32_t n_bins() const noexcept { return length_ / 2 + 1; }  // bins 0 .. length/2

  /// [transform][n], count x length, row-major: fill before execute().
  double* input() noexcept { return in_; }
  /// [transform][k], count x n_bins(), row-major: X_k = sum_n x[n] exp(-2 pi i k n / length).
  const fftw_complex* output() const noexcept { return out_; }

  void execute() noexcept { fftw_execute_dft_r2c(plan_, in_, out_); }

 private:
  std::uint32_t length_;
  std::uint32_t count_;
  double* in_ = nullptr;         // fftw_alloc_real
  fftw_complex* out_ = nullptr;  // fftw_alloc_complex
  fftw_plan plan_ = nullptr;
};

}  // namespace myoflow::features::detail
