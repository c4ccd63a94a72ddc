// Replaces the global operator new for the whole unit-test binary, so that a test can assert
// that a call allocated nothing (network_test.cpp: the batch-1 eval path). In its own
// translation unit: no code here frees what the replacement allocates, so GCC sees no
// new/free mismatch. Counting only; allocation still goes to malloc.

#include <doctest/doctest.h>

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> g_allocations{0};
}

long model_test_allocations() noexcept { return g_allocations.load(std::memory_order_relaxed); }

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

TEST_SUITE("model.networks") {
TEST_CASE("the allocation counter of the no-allocation tests counts operator new") {
  const long before = model_test_allocations();
  auto* p = new int(3);
  CHECK(model_test_allocations() - before == 1);
  delete p;
}
}
