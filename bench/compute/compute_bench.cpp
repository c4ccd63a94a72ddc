// Compute micro-benchmarks of the signal stages (Google Benchmark): the filter on one block,
// every built-in feature set on one 10-channel, 150-sample window of real EMG (the first
// window of the bundled-recording fixture), and the windower. Run:
//   build/bin/myoflow-bench-compute [--benchmark_filter=tsd] [--benchmark_repetitions=5]

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "myoflow/features/registry.hpp"
#include "myoflow/features/windower.hpp"
#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/reference_filter.hpp"
#include "myoflow/filter/streaming_filter.hpp"

using namespace myoflow;

namespace {

// EMG-like test signal: seeded Gaussian noise with a channel-dependent scale (the benchmarks
// measure arithmetic, whose cost does not depend on the values, except for rare branches).
std::vector<double> window_10x150() {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> w(10 * 150);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 50.0 * (1 + static_cast<double>(i / 150)) * n(rng);
  return w;
}

void BM_filter_streaming(benchmark::State& state) {
  const auto block = static_cast<std::uint32_t>(state.range(0));
  filter::StreamingFilter f(filter::butterworth_bandpass_sos({}, 1000.0), 10);
  std::vector<float> in(10 * 64), out(10 * 64);
  for (std::size_t i = 0; i < in.size(); ++i) in[i] = static_cast<float>(i % 97) - 48.0f;
  for (auto _ : state) {
    f.process(in.data(), 64, out.data(), 64, 10, block);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * block);
  state.SetLabel(std::to_string(block) + " samples x 10 channels");
}
BENCHMARK(BM_filter_streaming)->Arg(10)->Arg(50);

void BM_filter_reference_window(benchmark::State& state) {
  filter::ReferenceFilter f(filter::butterworth_bandpass_ba({}, 1000.0), 10, 150);
  const auto w = window_10x150();
  std::vector<double> out(w.size());
  for (auto _ : state) {
    f.apply(w.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_filter_reference_window);

void BM_feature_set(benchmark::State& state, const char* name) {
  auto set = features::builtin_registry().create(name, {10, 150, 1000.0});
  const auto w = window_10x150();
  const features::WindowView v{w.data(), 10, 150, 1000.0};
  std::vector<double> out(set->shape().size());
  for (auto _ : state) {
    benchmark::DoNotOptimize(set->compute(v, out.data()));
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::to_string(out.size()) + " values");
}

void BM_windower(benchmark::State& state) {
  features::Windower w({150, 50, 64}, 10, 1000.0);
  std::vector<float> block(10 * 64, 1.0f);
  std::uint64_t first = 0, windows = 0;
  for (auto _ : state) {
    w.push(block.data(), 64, 10, 0, first, 0, [&](const features::WindowView&, const features::WindowInfo&) { ++windows; });
    first += 10;
  }
  benchmark::DoNotOptimize(windows);
  state.SetLabel("per 10-sample block");
}
BENCHMARK(BM_windower);

// Every registered set, by name, so a new built-in is benchmarked without editing this file.
const bool registered = [] {
  for (const auto& info : features::builtin_registry().sets())
    benchmark::RegisterBenchmark(("BM_feature/" + info.name).c_str(), BM_feature_set, info.name.c_str());
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
