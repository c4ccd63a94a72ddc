// Fuzz target: the CSV reader (generic.cpp) and, under it, the text-table reader every text
// format goes through (text_table.cpp). The first byte picks the options (delimiter, header
// rows, label column, channel count), the rest is the file.

#include "fuzz_support.hpp"
#include "myoflow/ingest/generic.hpp"
#include "recording_invariants.hpp"

using namespace myoflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file("csv");
  if (size == 0) return 0;
  const std::uint8_t o = data[0];
  ingest::CsvOptions opt;
  opt.sample_rate_hz = 1000.0;
  constexpr char delimiters[4] = {',', ';', '\t', ' '};
  opt.delimiter = delimiters[o & 3];
  opt.skip_rows = (o >> 2) & 1;
  switch ((o >> 3) & 3) {
    case 1: opt.label_column_last = true; break;
    case 2: opt.label_column = 0; break;
    case 3: opt.label_column = (o >> 6) & 3; break;
    default: break;
  }
  if (o & 0x20) opt.n_channels = 2;
  const std::string& path = file.set(data + 1, size - 1);
  fuzz::refusing([&] { fuzz::check_recording(ingest::read_csv_recording(path, opt)); });
  return 0;
}
