// Fuzz target: one 3DC EMG file (dataset_3dc.cpp: 10 comma-separated integers per line).

#include "fuzz_support.hpp"
#include "myoflow/ingest/dataset_3dc.hpp"
#include "recording_invariants.hpp"

using namespace myoflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file("3dc");
  const std::string& path = file.set(data, size);
  fuzz::refusing([&] {
    const auto r = ingest::read_3dc_file(path, 0, 3, 3);
    fuzz::check_recording(r);
    fuzz::require(r.n_channels == ingest::three_dc_channels, "10 channels");
  });
  return 0;
}
