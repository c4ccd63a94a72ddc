// Fuzz target: the .npy reader (runtime/npy.hpp) and the npy: recording on top of it
// (generic.cpp). The first byte picks the layout and whether the same array is read as the
// labels too; the rest is the file.

#include "fuzz_support.hpp"
#include "myoflow/ingest/generic.hpp"
#include "myoflow/runtime/npy.hpp"
#include "recording_invariants.hpp"

using namespace myoflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file("npy");
  if (size == 0) return 0;
  const std::uint8_t o = data[0];
  const std::string& path = file.set(data + 1, size - 1);
  fuzz::refusing([&] {
    const runtime::NpyArray a = runtime::read_npy(path);
    std::size_t n = 1;
    for (auto d : a.shape) n *= d;
    fuzz::require(n == a.values.size(), "as many values as the shape holds");
  });
  ingest::NpyOptions opt;
  opt.sample_rate_hz = 2000.0;
  opt.channel_major = (o & 1) != 0;
  if (o & 2) opt.labels_path = path;
  if (o & 4) opt.n_channels = 1;
  fuzz::refusing([&] { fuzz::check_recording(ingest::read_npy_recording(path, opt)); });
  return 0;
}
