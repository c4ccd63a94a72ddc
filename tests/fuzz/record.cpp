// Fuzz target: recording segments (stages/record reader.cpp): scan_segment() over the bytes, which
// never throws, never reads outside them, and lists only records that lie whole inside them;
// then every message decoded as the type its stream names.

#include <cstdio>
#include <cstdlib>

#include "myoflow/record/reader.hpp"

using namespace myoflow;

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz: scan invariant broken: %s\n", what);
    std::abort();
  }
}

template <msg::Topic T> void decode_as(const record::Segment& seg, const record::MessageRef& m) {
  static T out;
  (void)record::decode(seg, m, out);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  record::Segment seg;
  seg.bytes.assign(data, data + size);
  seg.scan = record::scan_segment(seg.bytes, "fuzz input");
  const auto& scan = seg.scan;
  require(scan.valid_bytes <= size, "valid_bytes within the input");
  for (const auto& m : scan.messages) {
    require(m.offset <= size && m.payload_bytes <= size - m.offset, "a message lies inside the input");
    require(m.stream < scan.header.streams.size(), "a message names a stream of the header");
    const std::string& type = seg.stream(m).type;
    if (type == "SampleBlock") decode_as<msg::SampleBlock>(seg, m);
    else if (type == "FeatureFrame") decode_as<msg::FeatureFrame>(seg, m);
    else if (type == "Prediction") decode_as<msg::Prediction>(seg, m);
    else if (type == "LabelSpan") decode_as<msg::LabelSpan>(seg, m);
    else if (type == "ModelUpdate") decode_as<msg::ModelUpdate>(seg, m);
  }
  return 0;
}
