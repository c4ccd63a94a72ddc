// Fuzz target: source URIs (stages/ingest uri.cpp): parse_uri, parse_index_list over every value,
// and open_source, which checks each scheme's keys and plans the source (no recording is read:
// a valid synthetic: URI may rightly ask for gigabytes).

#include <string_view>

#include "fuzz_support.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/ingest/uri.hpp"

using namespace myoflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::refusing([&] {
    const ingest::Uri u = ingest::parse_uri(text);
    for (const auto& kv : u.params) fuzz::refusing([&] { ingest::parse_index_list(kv.second, kv.first); });
  });
  fuzz::refusing([&] { ingest::open_source(text); });
  return 0;
}
