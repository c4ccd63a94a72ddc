// Fuzz target: one Kanoga CSV file (kanoga.cpp: 8 comma-separated decimal numbers per line).

#include "fuzz_support.hpp"
#include "myoflow/ingest/kanoga.hpp"
#include "recording_invariants.hpp"

using namespace myoflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file("kanoga");
  const std::string& path = file.set(data, size);
  fuzz::refusing([&] {
    const auto r = ingest::read_kanoga_file(path, 1, 1, 1);
    fuzz::check_recording(r);
    fuzz::require(r.n_channels == ingest::kanoga_channels, "8 channels");
  });
  return 0;
}
