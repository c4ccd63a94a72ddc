// The networks' matrix product (stages/model/src/gemm.hpp) on the ConvNet's and the TSD DNN's
// training shapes at batch 128 (the DANN batch), one thread (the kernel) and split over two
// (the product as the layers call it). GFLOP/s is 2 m n k per second. Run:
//   build/bin/myoflow-bench-gemm [--benchmark_filter=conv2] [--benchmark_repetitions=3]
// Names: gemm/<shape>/threads:<1|2>.

#include <benchmark/benchmark.h>

#include <cstddef>
#include <string>
#include <vector>

#include "gemm.hpp"

namespace {

struct Shape {
  const char* name;
  std::size_t m, n, k;
};

// conv: m = batch x output pixels, n = output channels, k = in x kh x kw (convnet.hpp);
// dW = dY^T col (m = out, k = rows), dX = dY W (n = fan-in).
constexpr Shape shapes[] = {
    {"conv1_forward", 128 * 126, 16, 112},  {"conv2_forward", 128 * 60, 32, 336},
    {"conv3_forward", 128 * 18, 64, 672},   {"conv4_forward", 128, 128, 1152},
    {"conv1_dW", 16, 112, 128 * 126},       {"conv2_dW", 32, 336, 128 * 60},
    {"conv3_dW", 64, 672, 128 * 18},        {"conv2_dX", 128 * 60, 336, 32},
    {"conv3_dX", 128 * 18, 672, 64},        {"tsd-dnn_block1_forward", 128, 200, 385},
};

void run(benchmark::State& state, const Shape& s, myoflow::model::detail::GemmFn f) {
  std::vector<float> a(s.m * s.k, 0.5f), b(s.k * s.n, 0.25f), c(s.m * s.n);
  for (auto _ : state) {
    f(s.m, s.n, s.k, a.data(), s.k, b.data(), s.n, nullptr, c.data(), s.n);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * static_cast<double>(s.m * s.n * s.k) * 1e-9,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (const Shape& s : shapes) {
    const std::string name = std::string("gemm/") + s.name;
    // Wall time: the split product's second half runs on the helper thread.
    benchmark::RegisterBenchmark((name + "/threads:1").c_str(),
                                 [&s](benchmark::State& st) { run(st, s, myoflow::model::detail::kernel()); })
        ->UseRealTime();
    benchmark::RegisterBenchmark((name + "/threads:2").c_str(),
                                 [&s](benchmark::State& st) { run(st, s, myoflow::model::detail::gemm()); })
        ->UseRealTime();
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
