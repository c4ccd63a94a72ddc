// myoflow-bundle: packs one 3DC participant (train and test, every cycle and gesture) into a
// bundle (myoflow/ingest/bundle.hpp), after proving the packing lossless.
//
//   myoflow-bundle ../shared/data/3dc-dataset 1 data/bundled/3dc-participant1.myob > manifest.tsv
//
// For every file it checks that the 3DC text rendered from the parsed samples is byte for byte
// the file (so the bundle's text_crc32 is the CRC-32 of the original file), then writes the
// bundle, decodes it again and compares every sample, label and id. Prints a manifest
// (origin, samples, CRC-32 of the original file) on stdout and a summary on stderr.

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "myoflow/ingest/bundle.hpp"
#include "myoflow/ingest/dataset_3dc.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::ingest;

namespace {

constexpr const char* usage =
    "usage: myoflow-bundle <3dc-root> <participant> <out.myob>\n"
    "Packs <3dc-root>/Participant<participant>/{train,test}/EMG/*.txt (88 files) into a bundle,\n"
    "checks it decodes to exactly the text files, and prints a manifest (origin, samples, crc32).\n";

int run(const std::string& root, const std::string& participant_text, const std::string& out) {
  std::uint32_t participant = 0;
  try {
    std::size_t used = 0;
    const unsigned long p = std::stoul(participant_text, &used);
    if (used != participant_text.size() || p > 1'000'000) throw std::invalid_argument("range");
    participant = static_cast<std::uint32_t>(p);
  } catch (const std::exception&) {
    throw Error(Exit::usage, "participant '{}' is not a number such as 1", participant_text);
  }
  ThreeDcSelection sel;
  sel.participant = participant;
  auto source = open_3dc(root, sel);
  std::vector<Recording> recs;
  const std::filesystem::path base(root);
  while (auto r = source->next()) {
    // Lossless means: the text rendered from what was parsed is the file.
    const std::string text = canonical_3dc_text(*r);
    std::string file;
    {
      std::FILE* f = std::fopen(r->origin.c_str(), "rb");
      if (f == nullptr) throw Error(Exit::data, "{}: cannot open", r->origin);
      char buf[1 << 16];
      std::size_t got = 0;
      while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) file.append(buf, got);
      std::fclose(f);
    }
    if (file != text && file != text + "\n") {
      std::size_t at = 0;
      while (at < file.size() && at < text.size() && file[at] == text[at]) ++at;
      throw Error(Exit::data, "{}: differs from its canonical 3DC text at byte {} (e.g. a '+', a leading zero or "
                  "spaces): the bundle could not reproduce it byte for byte", r->origin, at);
    }
    if (file != text)
      fmt::print(stderr, "note: {} ends with a newline; the bundle's text_crc32 is of the text without it\n", r->origin);
    r->origin = std::filesystem::relative(r->origin, base).generic_string();
    recs.push_back(std::move(*r));
  }
  write_bundle(recs, out);

  const std::vector<Recording> back = read_bundle(out);
  if (back.size() != recs.size()) throw Error(Exit::software, "{}: decoded {} recordings of {}", out, back.size(), recs.size());
  std::size_t samples = 0;
  const BundleReader index(out);
  fmt::print("# origin\tsamples\tcrc32 of the original file (zlib/Python zlib.crc32)\n");
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const Recording& a = recs[i];
    const Recording& b = back[i];
    if (a.samples.size() != b.samples.size() ||
        std::memcmp(a.samples.data(), b.samples.data(), a.samples.size() * sizeof(float)) != 0 || a.labels != b.labels ||
        a.session_id != b.session_id || a.recording_id != b.recording_id || a.n_channels != b.n_channels ||
        a.sample_rate_hz != b.sample_rate_hz)
      throw Error(Exit::software, "{}: recording {} ({}) does not decode to what was written", out, i, a.origin);
    samples += a.n_samples();
    fmt::print("{}\t{}\t{:08x}\n", a.origin, a.n_samples(), index.entries()[i].text_crc32);
  }
  const auto bytes = std::filesystem::file_size(out);
  fmt::print(stderr, "{}: {} recordings, {} samples x 10 channels, {} bytes ({:.2f} bytes per value); decodes "
             "bit-identically\n", out, recs.size(), samples, bytes,
             static_cast<double>(bytes) / static_cast<double>(samples * 10));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    std::fputs(usage, stdout);
    return 0;
  }
  if (argc != 4) {
    std::fputs(usage, stderr);
    return static_cast<int>(Exit::usage);
  }
  try {
    return run(argv[1], argv[2], argv[3]);
  } catch (const Error& e) {
    fmt::print(stderr, "myoflow-bundle: {}\n", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    fmt::print(stderr, "myoflow-bundle: {}\n", e.what());
    return static_cast<int>(Exit::software);
  }
}
