// The GEMM kernels behind every conv and linear layer (stages/model/src/gemm.hpp, internal):
// the AVX-512F and AVX2 kernels give the same bits (one FMA chain per element, k in order), and
// both agree with the portable loop to float rounding, over shapes that hit every tile and tail.

#include <doctest/doctest.h>

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>
#include <random>
#include <string>
#include <vector>

#include "../../../stages/model/src/gemm.hpp"
#include "../../../stages/model/src/runs.hpp"
#include "myoflow/model/threads.hpp"

using namespace myoflow::model::detail;

TEST_CASE("the vector gemm kernels agree bit for bit and match the portable loop") {
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  const bool avx512 = __builtin_cpu_supports("avx512f") && avx2;
  if (!avx2) {
    MESSAGE("no AVX2 on this CPU: only the portable kernel runs");
    return;
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const std::size_t m : {1u, 2u, 5u, 6u, 7u, 13u})
    for (const std::size_t n : {1u, 8u, 15u, 16u, 17u, 31u, 33u, 64u, 130u})
      for (const std::size_t k : {1u, 3u, 112u}) {
        std::vector<float> a(m * k), b(k * n), bias(n), c2(m * n), c5(m * n), cp(m * n);
        for (auto* v : {&a, &b, &bias})
          for (auto& x : *v) x = u(rng);
        gemm_avx2(m, n, k, a.data(), k, b.data(), n, bias.data(), c2.data(), n);
        gemm_portable(m, n, k, a.data(), k, b.data(), n, bias.data(), cp.data(), n);
        for (std::size_t i = 0; i < cp.size(); ++i) REQUIRE(std::abs(c2[i] - cp[i]) <= 1e-5f * static_cast<float>(k));
        if (avx512) {
          gemm_avx512(m, n, k, a.data(), k, b.data(), n, bias.data(), c5.data(), n);
          INFO("m ", m, " n ", n, " k ", k);
          REQUIRE(c5 == c2);
        }
      }
  CHECK(std::string(gemm_name()) == (avx512 ? "avx512f" : "avx2-fma"));
}

TEST_CASE("a long k run in blocks (the AVX-512 kernel) gives the bits of one unblocked chain") {
  __builtin_cpu_init();
  if (!(__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) {
    MESSAGE("no AVX-512F on this CPU: the blocked kernel does not run");
    return;
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  // k blocks of 64 Ki floats of B: n 130 -> 504 rows per block, n 1030 -> 64; k past two blocks,
  // not a multiple of the block, rows past one tile, with and without a bias.
  struct Shape {
    std::size_t m, n, k;
  };
  for (const Shape s : {Shape{13, 130, 1500}, Shape{7, 1030, 300}, Shape{16, 112, 2000}})
    for (const bool with_bias : {false, true}) {
      std::vector<float> a(s.m * s.k), b(s.k * s.n), bias(s.n), c2(s.m * s.n), c5(s.m * s.n);
      for (auto* v : {&a, &b, &bias})
        for (auto& x : *v) x = u(rng);
      const float* bp = with_bias ? bias.data() : nullptr;
      gemm_avx2(s.m, s.n, s.k, a.data(), s.k, b.data(), s.n, bp, c2.data(), s.n);
      gemm_avx512(s.m, s.n, s.k, a.data(), s.k, b.data(), s.n, bp, c5.data(), s.n);
      INFO("m ", s.m, " n ", s.n, " k ", s.k, " bias ", with_bias);
      CHECK(c5 == c2);
    }
}

TEST_CASE("the transposed-A accumulating kernels give the plain product's bits, k in one call or two") {
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  const bool avx512 = __builtin_cpu_supports("avx512f") && avx2;
  struct Kernel {
    const char* name;
    GemmFn plain, at_acc;
    bool available;
  };
  const Kernel kernels[] = {{"portable", &gemm_portable, &gemm_at_acc_portable, true},
                            {"avx2", &gemm_avx2, &gemm_at_acc_avx2, avx2},
                            {"avx512", &gemm_avx512, &gemm_at_acc_avx512, avx512}};
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  // The shapes of a conv layer's weight gradient over example chunks (m = output channels, k the
  // chunk's rows, long enough for the AVX-512 kernel's own k blocks), and row and column tails.
  struct Shape {
    std::size_t m, n, k, k1;
  };
  for (const Kernel& kernel : kernels) {
    if (!kernel.available) continue;
    for (const Shape s : {Shape{16, 64, 1512, 504}, Shape{7, 1030, 300, 130}, Shape{13, 33, 10, 1}})
      for (const bool with_bias : {false, true}) {
        std::vector<float> a(s.m * s.k), at(s.k * s.m), b(s.k * s.n), bias(s.n), one(s.m * s.n), two(s.m * s.n, 0.0f);
        for (auto* v : {&a, &b, &bias})
          for (auto& x : *v) x = u(rng);
        for (std::size_t i = 0; i < s.m; ++i)
          for (std::size_t p = 0; p < s.k; ++p) at[p * s.m + i] = a[i * s.k + p];
        const float* bp = with_bias ? bias.data() : nullptr;
        kernel.plain(s.m, s.n, s.k, a.data(), s.k, b.data(), s.n, bp, one.data(), s.n);
        kernel.at_acc(s.m, s.n, s.k1, at.data(), s.m, b.data(), s.n, nullptr, two.data(), s.n);
        kernel.at_acc(s.m, s.n, s.k - s.k1, at.data() + s.k1 * s.m, s.m, b.data() + s.k1 * s.n, s.n, bp, two.data(), s.n);
        INFO(kernel.name, " m ", s.m, " n ", s.n, " k ", s.k, " bias ", with_bias);
        CHECK(one == two);
      }
  }
}

TEST_CASE("im2col's run copy: the AVX-512F one gives the portable one's result, every length and tail") {
  __builtin_cpu_init();
  const bool avx512 = __builtin_cpu_supports("avx512f");
  std::vector<float> src(4000);
  for (std::size_t i = 0; i < src.size(); ++i) src[i] = static_cast<float>(i) * 0.5f - 3.0f;
  for (const std::size_t len : {1u, 4u, 15u, 16u, 17u, 28u, 33u, 112u})
    for (const std::size_t stride : {1u, 4u, 16u}) {
      const std::size_t count = 18, width = len + 5;  // destination rows longer than a run: the gap stays untouched
      std::vector<float> want(count * width, -7.0f), got(count * width, -7.0f), dispatched(count * width, -7.0f);
      copy_runs_portable(want.data(), width, src.data() + 3, stride, count, len);
      copy_runs(dispatched.data(), width, src.data() + 3, stride, count, len);
      INFO("len ", len, " stride ", stride);
      CHECK(dispatched == want);
      bool copied = true;
      for (std::size_t r = 0; r < count; ++r)
        for (std::size_t j = 0; j < width; ++j)
          copied = copied && want[r * width + j] == (j < len ? src[3 + r * stride + j] : -7.0f);
      CHECK(copied);
      if (avx512) {
        copy_runs_avx512(got.data(), width, src.data() + 3, stride, count, len);
        CHECK(got == want);
      }
    }
}

TEST_CASE("a product split over two threads gives the same bits as one thread, by rows and by columns") {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  // Above the split threshold (2^23 multiply-adds), odd sizes; 16 rows are split by columns (a
  // conv layer's weight gradient), 301 by rows.
  struct Shape {
    std::size_t m, n, k;
  };
  for (const Shape s : {Shape{301, 130, 501}, Shape{16, 130, 8200}}) {
    std::vector<float> a(s.m * s.k), b(s.k * s.n), bias(s.n), one(s.m * s.n), two(s.m * s.n);
    for (auto* v : {&a, &b, &bias})
      for (auto& x : *v) x = u(rng);
    const int before = myoflow::model::threads();
    myoflow::model::set_threads(1);
    gemm()(s.m, s.n, s.k, a.data(), s.k, b.data(), s.n, bias.data(), one.data(), s.n);
    myoflow::model::set_threads(2);
    gemm()(s.m, s.n, s.k, a.data(), s.k, b.data(), s.n, bias.data(), two.data(), s.n);
    myoflow::model::set_threads(before);
    INFO("m ", s.m);
    CHECK(one == two);
  }
}

TEST_CASE("the product helper runs at the scheduling class and nice value of the thread whose half it takes") {
  if (std::thread::hardware_concurrency() < 2) return;  // no helper on one core
  const int before = myoflow::model::threads();
  myoflow::model::set_threads(2);
  const std::size_t m = 301, n = 130, k = 501;  // above the split threshold
  std::vector<float> a(m * k, 0.5f), b(k * n, 0.25f), c(m * n);
  // What the adapt stage's worker does: an idle-class, niced thread runs a large product.
  std::thread worker([&] {
    REQUIRE(setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 10) == 0);
    sched_param none{};
    REQUIRE(sched_setscheduler(0, SCHED_IDLE, &none) == 0);
    gemm()(m, n, k, a.data(), k, b.data(), n, nullptr, c.data(), n);
  });
  worker.join();
  myoflow::model::set_threads(before);
  int helpers = 0;
  for (const auto& t : std::filesystem::directory_iterator("/proc/self/task")) {
    std::string comm;
    std::getline(std::ifstream(t.path() / "comm"), comm);
    if (comm != "myoflow-gemm") continue;
    ++helpers;
    const auto tid = static_cast<pid_t>(std::stoi(t.path().filename().string()));
    CHECK(sched_getscheduler(tid) == SCHED_IDLE);
    CHECK(getpriority(PRIO_PROCESS, static_cast<id_t>(tid)) == 10);
  }
  CHECK(helpers == 1);
}
