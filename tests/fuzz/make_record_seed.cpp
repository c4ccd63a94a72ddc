// Writes the seed of the record fuzz target (tests/fuzz/corpus/record/): a small real segment of
// two SampleBlocks and a LabelSpan, by the record writer itself. Built in the fuzz build only:
//   build-fuzz/fuzz/fuzz-make-record-seed <dir>
#include <cstddef>
#include <cstdio>

#include "myoflow/record/writer.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <dir>\n", argv[0]);
    return 2;
  }
  record::WriterConfig cfg;
  cfg.dir = argv[1];
  cfg.index_every = 2;
  cfg.fsync = record::parse_fsync("none");
  cfg.text = "graph: fuzz-seed";
  record::Writer w(cfg, {{"raw", "SampleBlock", sizeof(msg::SampleBlock), msg::schema_version},
                         {"labels", "LabelSpan", sizeof(msg::LabelSpan), msg::schema_version}});
  for (std::uint64_t seq = 0; seq < 2; ++seq) {
    msg::SampleBlock b{};
    b.hdr.schema_version = msg::schema_version;
    b.hdr.seq = seq;
    b.n_channels = 2;
    b.n_samples = 4;
    b.sample_rate_hz = 1000;
    b.first_sample_index = seq * 4;
    for (int s = 0; s < 4; ++s) b.data[0][s] = static_cast<float>(s), b.data[1][s] = -static_cast<float>(s);
    // Only the rows of the 2 channels used: the reader zero-fills what a record does not store.
    constexpr auto used = static_cast<std::uint32_t>(offsetof(msg::SampleBlock, data) + 2 * sizeof b.data[0]);
    w.append(0, &b, used, 1'700'000'000'000'000'000 + static_cast<std::int64_t>(seq), seq, 0);
  }
  msg::LabelSpan l{};
  l.hdr.schema_version = msg::schema_version;
  l.first_window = 0;
  l.last_window = 3;
  l.gesture = 2;
  w.append(1, &l, sizeof l, 1'700'000'000'000'000'100, 0, 0);
  w.close();
  return 0;
}
