#include "myoflow/ingest/bundle.hpp"

#include <doctest/doctest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <unistd.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/dataset_3dc.hpp"
#include "myoflow/ingest/source.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;
using myoflow::test::shared_data;

namespace {

namespace fs = std::filesystem;

// A private scratch folder, removed at the end of the test.
struct Scratch {
  fs::path dir;
  Scratch() {
    dir = fs::temp_directory_path() / ("myoflow-bundle-test-" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string file(const std::string& name) const { return (dir / name).string(); }
};

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

Recording integer_recording() {
  Recording r;
  r.origin = "int";
  r.session_id = 3;
  r.recording_id = 3017;
  r.n_channels = 3;
  r.sample_rate_hz = 1000.0;
  // Extremes of the integer encoding (+-2^24), sign changes, and constant runs.
  const float v[] = {0, 16777216, -16777216, 1, -1, 0, 5, 5, 5, -30000, 30000, 7, 16777216, -16777216, 0};
  r.samples.assign(std::begin(v), std::end(v));
  r.labels = {-1, 2, 2, 2, 10};
  return r;
}

Recording float_recording() {
  Recording r;
  r.origin = "float";
  r.session_id = 1;
  r.recording_id = 1;
  r.n_channels = 2;
  r.sample_rate_hz = 200.0;
  // Non-integers, a negative zero (integral, but not bit-identical as an int), denormals, extremes.
  const float v[] = {0.0018529f, -0.0f, 1e-40f, -3.4e38f, 3.4e38f, 0.5f, 1.0f, -2.25f};
  r.samples.assign(std::begin(v), std::end(v));
  r.labels = {0, 0, 1, 1};
  return r;
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return std::move(s).str();
}

}  // namespace

TEST_SUITE("ingest.bundle") {

TEST_CASE("write_bundle then read_bundle is bit-identical for integer and float recordings") {
  const Scratch s;
  const std::vector<Recording> in = {integer_recording(), float_recording()};
  write_bundle(in, s.file("b.myob"));
  const BundleReader reader(s.file("b.myob"));
  REQUIRE(reader.entries().size() == 2);
  CHECK(reader.entries()[0].encoding == 1);
  CHECK(reader.entries()[1].encoding == 2);
  CHECK(reader.entries()[0].text_crc32 == crc32_of(canonical_3dc_text(in[0])));
  CHECK(reader.entries()[1].text_crc32 == 0);
  const auto out = read_bundle(s.file("b.myob"));
  REQUIRE(out.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    CAPTURE(i);
    CHECK(same_bits(out[i].samples, in[i].samples));
    CHECK(out[i].labels == in[i].labels);
    CHECK(out[i].session_id == in[i].session_id);
    CHECK(out[i].recording_id == in[i].recording_id);
    CHECK(out[i].n_channels == in[i].n_channels);
    CHECK(out[i].sample_rate_hz == in[i].sample_rate_hz);
    CHECK(out[i].origin == s.file("b.myob") + "#" + in[i].origin);
  }
  CHECK(std::signbit(out[1].samples[1]));  // -0.0 stays -0.0
}

TEST_CASE("the 3DC text form is the file format and CRC-32 is zlib's") {
  Recording r;
  r.n_channels = 2;
  r.samples = {1, -2, 30, 0};
  CHECK(canonical_3dc_text(r) == "1,-2\n30,0");
  CHECK(crc32_of("123456789") == 0xCBF43926u);  // the CRC-32 check value
  r.samples[0] = 0.5f;
  CHECK_THROWS_AS(canonical_3dc_text(r), Error);
}

TEST_CASE("the bundled recording is 3DC Participant1, 88 recordings, decoding to the original files") {
  const std::string path = default_bundle_path();
  REQUIRE_MESSAGE(fs::exists(path), path);
  CHECK(fs::file_size(path) <= 10u * 1024 * 1024);
  const BundleReader reader(path);
  const auto& e = reader.entries();
  REQUIRE(e.size() == 88);
  std::size_t samples = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    CAPTURE(i);
    const std::uint32_t session = i < 44 ? 0 : 1;
    const auto cycle = static_cast<std::uint32_t>((i % 44) / 11), gesture = static_cast<std::uint32_t>(i % 11);
    CHECK(e[i].session_id == session);
    CHECK(e[i].recording_id == three_dc_recording_id(session, cycle, gesture));
    CHECK(e[i].origin == fmt::format("Participant1/{}/EMG/3dc_EMG_gesture_{}_{}.txt", session == 0 ? "train" : "test",
                                     cycle, gesture));
    const Recording r = reader.read(i);  // checks samples_crc32
    CHECK(r.n_channels == 10);
    CHECK(r.sample_rate_hz == 1000.0);
    CHECK(r.labels == std::vector<std::int32_t>(r.n_samples(), static_cast<std::int32_t>(gesture)));
    // text_crc32 is the CRC-32 of the original file (myoflow-bundle checked the file is exactly this
    // text; data/bundled/SOURCE.md lists them): the decoded samples render to the original bytes.
    CHECK(crc32_of(canonical_3dc_text(r)) == e[i].text_crc32);
    samples += r.n_samples();
  }
  CHECK(samples == 420'903);
  CHECK(e[0].text_crc32 == 0xa75b2fbau);  // Participant1/train/EMG/3dc_EMG_gesture_0_0.txt, from its manifest

  // With the real dataset beside the repository, compare with the text files themselves.
  const std::string shared = shared_data();
  if (shared.empty()) return;
  auto text = open_source("3dc:" + shared + "/3dc-dataset?participant=1");
  auto bundled = open_source("bundled:");
  std::size_t n = 0;
  while (auto a = text->next()) {
    auto b = bundled->next();
    REQUIRE(b.has_value());
    CAPTURE(a->origin);
    CHECK(same_bits(a->samples, b->samples));
    CHECK(a->labels == b->labels);
    CHECK(a->session_id == b->session_id);
    CHECK(a->recording_id == b->recording_id);
    ++n;
  }
  CHECK(n == 88);
  CHECK_FALSE(bundled->next().has_value());
}

TEST_CASE("bundled: selects by split, cycle and gesture in the order listed") {
  const auto recs = read_all(*open_source("bundled:?split=test&cycles=2&gestures=3,1"));
  REQUIRE(recs.size() == 2);
  CHECK(recs[0].recording_id == 1203);
  CHECK(recs[1].recording_id == 1201);
  CHECK(recs[0].origin.ends_with("#Participant1/test/EMG/3dc_EMG_gesture_2_3.txt"));
  auto src = open_source("bundled:?split=test,train&gestures=0");
  CHECK(src->info().n_recordings == 8);
  CHECK(src->info().n_channels == 10);
  const auto first = src->next();
  REQUIRE(first.has_value());
  CHECK(first->recording_id == 1000);  // test first, as listed
  CHECK(has(error_message(Exit::usage, [] { open_source("bundled:?gestures=12"); }), "matches none"));
  CHECK(has(error_message(Exit::data, [] { open_source("bundled:?channels=8"); }), "contradicts"));
}

TEST_CASE("bundled: shuffled plays each cycle's 11 gestures in a seeded order, the same on every platform") {
  auto order = [](const std::string& q) {
    std::vector<std::uint32_t> v;
    auto src = open_source("bundled:?split=train&" + q);
    for (std::size_t i = 0; i < src->info().n_recordings; ++i) v.push_back(src->next()->recording_id);
    return v;
  };
  const auto a = order("order=shuffled&seed=1");
  REQUIRE(a.size() == 44);
  CHECK(a == order("order=shuffled&seed=1"));
  CHECK(a != order("order=shuffled&seed=2"));
  for (std::uint32_t c = 0; c < 4; ++c) {
    std::set<std::uint32_t> g;
    for (std::size_t i = 0; i < 11; ++i) {
      CHECK(a[c * 11 + i] / 100 == c);
      g.insert(a[c * 11 + i] % 100);
    }
    CHECK(g.size() == 11);
  }
  // Pinned: mt19937_64 and our Fisher-Yates are fully specified, so this order is portable.
  const std::vector<std::uint32_t> cycle0(a.begin(), a.begin() + 11);
  INFO("cycle 0 order for seed 1: " << fmt::format("{}", fmt::join(cycle0, ",")));
  CHECK(cycle0 == std::vector<std::uint32_t>{4, 8, 7, 1, 5, 3, 9, 6, 0, 10, 2});
}

TEST_CASE("MYOFLOW_BUNDLED overrides the default path, bundled:<path> overrides both") {
  const Scratch s;
  write_bundle({integer_recording()}, s.file("one.myob"));
  ::setenv("MYOFLOW_BUNDLED", s.file("one.myob").c_str(), 1);
  const std::string from_env = default_bundle_path();
  const auto n_env = open_source("bundled:")->info().n_recordings;
  ::unsetenv("MYOFLOW_BUNDLED");
  CHECK(from_env == s.file("one.myob"));
  CHECK(n_env == 1);
  CHECK(open_source("bundled:" + s.file("one.myob"))->info().n_recordings == 1);
  CHECK(has(error_message(Exit::data, [&] { open_source("bundled:" + s.file("none.myob")); }), "MYOFLOW_BUNDLED"));
}

TEST_CASE("a damaged bundle is a data error naming the file and what is wrong") {
  const Scratch s;
  write_bundle({integer_recording(), float_recording()}, s.file("good.myob"));
  const std::string good = read_bytes(s.file("good.myob"));
  SUBCASE("truncated anywhere") {
    for (std::size_t cut : {std::size_t{0}, std::size_t{10}, std::size_t{30}, good.size() / 2, good.size() - 1}) {
      CAPTURE(cut);
      write_bytes(s.file("cut.myob"), good.substr(0, cut));
      const auto m = error_message(Exit::data, [&] { read_bundle(s.file("cut.myob")); });
      CHECK(has(m, "cut.myob"));
    }
    write_bytes(s.file("cut.myob"), good.substr(0, good.size() - 1));
    CHECK(has(error_message(Exit::data, [&] { read_bundle(s.file("cut.myob")); }), "truncated: payload"));
  }
  SUBCASE("not a bundle, another version, trailing bytes") {
    write_bytes(s.file("x.myob"), "MYOFLOWX" + good.substr(8));
    CHECK(has(error_message(Exit::data, [&] { read_bundle(s.file("x.myob")); }), "not a myoflow bundle"));
    std::string v2 = good;
    v2[8] = 2;
    write_bytes(s.file("x.myob"), v2);
    CHECK(has(error_message(Exit::data, [&] { read_bundle(s.file("x.myob")); }), "bundle version 2"));
    write_bytes(s.file("x.myob"), good + "junk");
    CHECK(has(error_message(Exit::data, [&] { read_bundle(s.file("x.myob")); }), "4 bytes follow"));
  }
  SUBCASE("a flipped byte in a header: the origin, an id, a label") {
    // Recording 0 starts at byte 16: u32 origin length, "int" (20), session_id (23), recording_id (27),
    // n_channels, rate, n_samples, encoding, n_runs, then the first run's label (59).
    for (std::size_t at : {std::size_t{20}, std::size_t{23}, std::size_t{27}, std::size_t{59}}) {
      CAPTURE(at);
      std::string bad = good;
      bad[at] = static_cast<char>(bad[at] ^ 0x01);
      write_bytes(s.file("hdr.myob"), bad);
      CHECK(has(error_message(Exit::data, [&] { BundleReader r(s.file("hdr.myob")); }), "recording 0"));
    }
  }
  SUBCASE("a flipped byte in the compressed samples") {
    std::string bad = good;
    bad[good.size() - 20] = static_cast<char>(bad[good.size() - 20] ^ 0x5a);
    write_bytes(s.file("flip.myob"), bad);
    const BundleReader r(s.file("flip.myob"));  // the headers are intact
    CHECK(r.read(0).n_samples() == 5);
    CHECK(has(error_message(Exit::data, [&] { r.read(1); }), "flip.myob: recording 1 (float)"));
  }
}

TEST_CASE("write_bundle refuses recordings whose sizes disagree or that hold NaN") {
  const Scratch s;
  Recording r = integer_recording();
  r.labels.pop_back();
  CHECK(has(error_message(Exit::data, [&] { write_bundle({r}, s.file("b.myob")); }), "do not fit 3 channels"));
  r = float_recording();
  r.samples[3] = std::numeric_limits<float>::quiet_NaN();
  CHECK(has(error_message(Exit::data, [&] { write_bundle({r}, s.file("b.myob")); }), "sample 1 channel 1 is not finite"));
  CHECK(has(error_message(Exit::data, [&] { write_bundle({}, s.file("no/such/dir/b.myob")); }), "cannot create"));
}

}  // TEST_SUITE

TEST_SUITE("ingest.source") {

TEST_CASE("the docs/ingest.md example reads the bundled test block, cycle 0") {
  std::size_t samples = 0, recordings = 0;
  //! [read a source]
  auto source = myoflow::ingest::open_source("bundled:?split=test&cycles=0");
  const auto& info = source->info();  // 10 channels at 1000 Hz, 11 recordings
  while (auto rec = source->next()) {
    // rec->samples is [sample][channel]; rec->labels[s] is the gesture (here rec->recording_id % 100).
    samples += rec->n_samples();
    ++recordings;
  }
  //! [read a source]
  CHECK(info.n_channels == 10);
  CHECK(info.sample_rate_hz == 1000.0);
  CHECK(recordings == 11);
  CHECK(samples > 11 * 4000);
}

}  // TEST_SUITE
