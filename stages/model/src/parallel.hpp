#pragma once
// Internal: the networks' one helper thread, shared by the matrix products (gemm.cpp) and the
// layers' element loops (im2col, col2im, batch norm, LeakyReLU, dropout).
//
// split(n, at, fn) runs fn(0, at) on the calling thread and fn(at, n) on the helper, then waits
// for both. Every caller splits work whose parts are independent (rows of a product, examples,
// channels) and never a reduction, so the result does not depend on the split or on the thread
// count: the determinism contract of gemm.hpp holds for every loop that uses it.
//
// The helper exists only with threads() == 2 (threads.hpp). It is started on the first split,
// sleeps on a condition variable between splits, and takes the scheduling class and nice value
// of the thread whose half it runs (the adapt stage's idle-class trainer must not get a helper at
// the live path's priority). No allocation per split. A split from a second thread while the
// helper is busy, or from inside a split, runs whole on its caller.

#include <cstddef>

namespace myoflow::model::detail {

using RangeFn = void (*)(const void* ctx, std::size_t begin, std::size_t end) noexcept;

/// Runs fn over [at, n) on the helper and [0, at) here; false (nothing run) when there is no
/// helper to be had.
bool split_on_helper(std::size_t n, std::size_t at, RangeFn fn, const void* ctx) noexcept;

/// Handing half a loop to the spinning helper costs about a µs, waking a sleeping one tens of µs
/// on a VM: loops over fewer values than this (about 10 µs of memory-bound work) run whole here.
inline constexpr std::size_t k_split_elements = std::size_t{1} << 15;

/// f(begin, end) over [0, n): split at `at` when `worth` (and 0 < at < n), else whole here.
/// f must not throw.
template <class F>
void split_if(bool worth, std::size_t n, std::size_t at, const F& f) noexcept {
  if (worth && at > 0 && at < n) {
    const RangeFn call = [](const void* ctx, std::size_t b, std::size_t e) noexcept {
      (*static_cast<const F*>(ctx))(b, e);
    };
    if (split_on_helper(n, at, call, &f)) return;
  }
  f(std::size_t{0}, n);
}

/// split_if() for an element loop: worth a helper when `elements` (the values it touches) reach
/// k_split_elements.
template <class F>
void split(std::size_t n, std::size_t at, std::size_t elements, const F& f) noexcept {
  split_if(elements >= k_split_elements, n, at, f);
}

/// split() at the middle.
template <class F>
void split_half(std::size_t n, std::size_t elements, const F& f) noexcept {
  split(n, n / 2, elements, f);
}

}  // namespace myoflow::model::detail
