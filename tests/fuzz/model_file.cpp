// Fuzz target: model files (stages/model model_file.cpp, docs/model-files.md) and what is built
// from them (make_classifier: LDA, Spectrogram ConvNet, TSD DNN), then one window classified.
//
// A model file ends in a CRC-32 of everything before it, which random bytes almost never match.
// Inputs whose first byte is odd are therefore also parsed with total_bytes and the CRC made
// right, so the fuzzer reaches the metadata, the tensors and the networks behind them.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <span>
#include <vector>

#include <zlib.h>

#include "fuzz_support.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/model_file.hpp"

using namespace myoflow;

namespace {

void parse_and_build(std::span<const std::uint8_t> bytes) {
  fuzz::refusing([&] {
    const model::ModelFile f = model::parse(bytes, "fuzz input");
    // What parse() accepts, serialize() must write and parse() read back the same.
    std::vector<std::uint8_t> again;
    try {
      again = model::serialize(f);
    } catch (const Error& e) {
      std::fprintf(stderr, "fuzz: parse() accepted a model serialize() refuses: %s\n", e.what());
      std::abort();
    }
    const model::ModelFile g = model::parse(again, "fuzz input, written back");
    if (g.tensors.size() != f.tensors.size() || g.meta.class_names != f.meta.class_names) std::abort();
    auto c = model::make_classifier(f);
    if (c->n_inputs() > (1u << 20) || c->n_classes() == 0) return;
    std::vector<float> x(c->n_inputs(), 0.5f), p(c->n_classes(), -1.0f);
    const std::int32_t k = c->classify(x, p);
    if (k >= static_cast<std::int32_t>(c->n_classes())) std::abort();
    if (k >= 0)
      for (float v : p)
        if (!std::isfinite(v)) std::abort();  // a decision must not come with NaN probabilities
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::span<const std::uint8_t> bytes(data + 1, size - 1);
  parse_and_build(bytes);
  if ((data[0] & 1) && bytes.size() >= 24) {
    std::vector<std::uint8_t> fixed(bytes.begin(), bytes.end());
    const std::uint64_t total = fixed.size();
    std::memcpy(fixed.data() + 12, &total, 8);
    const auto crc = static_cast<std::uint32_t>(::crc32(0L, fixed.data(), static_cast<uInt>(fixed.size() - 4)));
    std::memcpy(fixed.data() + fixed.size() - 4, &crc, 4);
    parse_and_build(fixed);
  }
  return 0;
}
