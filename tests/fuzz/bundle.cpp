// Fuzz target: the bundle reader (bundle.cpp): the index at construction, then every recording.
//
// Every recording header carries a CRC-32, which random bytes almost never match, so most inputs
// would stop there. Inputs whose first byte is odd are therefore read a second time with each
// header's CRC made right (walking the format as bundle.hpp gives it), so the fuzzer also reaches
// the checks behind it: sizes, label runs, the zlib payload, the samples' CRC.

#include <cstring>
#include <vector>

#include "fuzz_support.hpp"
#include "myoflow/ingest/bundle.hpp"
#include "recording_invariants.hpp"

using namespace myoflow;

namespace {

void read_all(const std::string& path) {
  fuzz::refusing([&] {
    const ingest::BundleReader reader(path);
    for (std::size_t i = 0; i < reader.entries().size(); ++i) {
      const ingest::Recording r = reader.read(i);
      fuzz::check_recording(r);
      fuzz::require(r.n_samples() == reader.entries()[i].n_samples, "the samples the header announced");
    }
  });
}

template <class T> bool get(const std::vector<std::uint8_t>& b, std::size_t& at, T& v) {
  if (b.size() < sizeof(T) || at > b.size() - sizeof(T)) return false;
  std::memcpy(&v, b.data() + at, sizeof(T));
  at += sizeof(T);
  return true;
}

// Rewrites every header_crc32 it can reach; stops at the first length that runs past the end.
void fix_header_crcs(std::vector<std::uint8_t>& b) {
  std::size_t at = 12;
  std::uint32_t n = 0;
  if (!get(b, at, n)) return;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::size_t start = at;
    std::uint32_t len = 0, u32 = 0, runs = 0;
    std::uint64_t u64 = 0;
    double rate = 0;
    if (!get(b, at, len) || len > b.size() - at) return;
    at += len;
    if (!get(b, at, u32) || !get(b, at, u32) || !get(b, at, u32) || !get(b, at, rate) || !get(b, at, u64) ||
        !get(b, at, u32) || !get(b, at, runs) || runs > (b.size() - at) / 8)
      return;
    at += std::size_t{runs} * 8;
    if (!get(b, at, u32) || !get(b, at, u32)) return;
    const std::uint32_t crc = ingest::crc32_of(std::string_view(reinterpret_cast<const char*>(b.data()) + start, at - start));
    if (b.size() < 4 || at > b.size() - 4) return;
    std::memcpy(b.data() + at, &crc, 4);
    at += 4;
    if (!get(b, at, u64) || u64 > b.size() - at) return;
    at += static_cast<std::size_t>(u64);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file("bundle");
  if (size == 0) return 0;
  read_all(file.set(data + 1, size - 1));
  if (data[0] & 1) {
    std::vector<std::uint8_t> fixed(data + 1, data + size);
    fix_header_crcs(fixed);
    read_all(file.set(fixed.data(), fixed.size()));
  }
  return 0;
}
