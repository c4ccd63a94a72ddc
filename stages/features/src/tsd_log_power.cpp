// The hot loop of TSD: ln(x^2 + eps)^2 for 55 columns of 150 samples per window, 8250 logs.
// This file alone is compiled with -ffast-math -fopenmp-simd (see CMakeLists.txt) so that GCC
// calls glibc's vector log (libmvec, at most 4 ulp) two or four samples at a time. Safe here:
// x^2 + eps is finite and positive for finite x; a non-finite x gives a garbage value that the
// caller's isfinite() check (compiled without -ffast-math) turns into a counted stand-in.

#include <cmath>
#include <cstdint>
#include <limits>

namespace myoflow::features::detail {

// Two clones, chosen when the program loads: 4 doubles per call where the CPU has AVX2, else 2.
__attribute__((target_clones("avx2", "default")))
void log_power_squared(const double* x, double* out, std::uint32_t n) noexcept {
  constexpr double eps = std::numeric_limits<double>::epsilon();  // numpy's spacing(1)
#pragma omp simd
  for (std::uint32_t k = 0; k < n; ++k) {
    const double l = std::log(x[k] * x[k] + eps);
    out[k] = l * l;
  }
}

}  // namespace myoflow::features::detail
