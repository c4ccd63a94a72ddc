// Fuzz target: the adapt stage's session store (stages/adapt store.cpp) opened over a file of
// fuzzed bytes: replay, torn-tail truncation, quarantine of a corrupted file. Then what recovery
// promises: the store reopens clean with the same records, and an appended record reads back.
// Each record's payload is decoded the way myoflow-adapt reads its record types (the first
// fields of each), so short payloads reach RecordReader's refusal.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "fuzz_support.hpp"
#include "myoflow/adapt/store.hpp"

using namespace myoflow;
namespace fs = std::filesystem;

namespace {

void decode(std::uint8_t type, std::span<const std::uint8_t> b) {
  adapt::RecordReader r(b);
  fuzz::refusing([&] {
    if (type == 1) {  // a window: index, stamp, recording, n, n floats
      r.get<std::uint64_t>();
      r.get<std::uint32_t>();
      r.get<std::int32_t>();
      const auto n = r.get<std::uint32_t>();
      if (n <= r.left() / sizeof(float)) {
        std::vector<float> v(n);
        r.get_floats(v.data(), n);
      }
    } else if (type == 3) {  // a span
      r.get<std::uint64_t>();
      r.get<std::uint64_t>();
      r.get<std::int32_t>();
      r.get<std::uint32_t>();
    } else if (type == 4 || type == 5) {
      r.get<std::uint64_t>();
    }
  });
}

const fs::path& dir() {
  static const fs::path d = [] {
    fs::path p = fs::path("/dev/shm") / ("myoflow-fuzz-store-" + std::to_string(getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path file = dir() / "session.log";
  fs::remove_all(dir());
  fs::create_directories(dir());
  {
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  std::uint64_t first = 0, second = 0, third = 0;
  fuzz::refusing([&] {
    {
      adapt::SessionStore s(file.string(), [&](std::uint8_t t, std::span<const std::uint8_t> b) { ++first; decode(t, b); });
      if (s.records() != first) std::abort();
    }
    {
      // After recovery the file is whole: nothing more to cut or quarantine, the same records.
      adapt::SessionStore s(file.string(), [&](std::uint8_t t, std::span<const std::uint8_t> b) { ++second; decode(t, b); });
      if (second != first || s.report().truncated || s.report().quarantined) std::abort();
      const std::uint8_t payload[12] = {1, 2, 3};
      s.append(4, payload);
    }
    adapt::SessionStore s(file.string(), [&](std::uint8_t, std::span<const std::uint8_t>) { ++third; });
    if (third != first + 1 || s.report().truncated || s.report().quarantined) std::abort();
  });
  return 0;
}
