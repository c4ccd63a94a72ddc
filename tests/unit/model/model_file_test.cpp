#include "myoflow/model/model_file.hpp"

#include <doctest/doctest.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::model;

namespace {

// CRC-32 (IEEE 802.3, reflected, as zlib and Python's zlib.crc32), bit by bit: an independent
// check of the stored checksum.
std::uint32_t reference_crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int b = 0; b < 8; ++b) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void put_u32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Recomputes the trailing CRC, so a corruption reaches the structure checks behind it.
void reseal(std::vector<std::uint8_t>& b) { put_u32(b, b.size() - 4, reference_crc32(b.data(), b.size() - 4)); }

// A little-endian reader for the layout test, written from the documented format, not the code.
struct Walk {
  const std::vector<std::uint8_t>& b;
  std::size_t at = 0;
  std::uint32_t u32() {
    REQUIRE(at + 4 <= b.size());
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v |= std::uint32_t{b[at + i]} << (8 * i);
    at += 4;
    return v;
  }
  std::uint64_t u64() {
    const std::uint64_t lo = u32();
    return lo | (std::uint64_t{u32()} << 32);
  }
  std::string text() {
    const std::uint32_t n = u32();
    REQUIRE(at + n <= b.size());
    std::string s(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
    at += n;
    return s;
  }
};

ModelFile sample_model() {
  ModelFile m;
  m.meta.architecture = "tsd-dnn";
  m.meta.class_names = {"neutral", "radial deviation", "wrist flexion", "ulnar deviation", "wrist extension",
                        "supination", "pronation", "power grip", "open hand", "chuck grip", "pinch grip"};
  m.meta.feature_set = "tsd";
  m.meta.feature_params = {{"n_channels", "10"}, {"normalisation", "log"}};
  m.meta.filter_mode = "reference";
  m.meta.window_ms = 150.0;
  m.meta.hop_ms = 12.5;
  m.meta.n_channels = 10;
  m.meta.sample_rate_hz = 1000.0;
  m.meta.training_data = "3DC Participant1 train, cycles 0-3 (sha256 1f2e...)";
  m.meta.created_utc = "2025-01-31T12:00:00Z";
  m.meta.model_version = 42;
  m.meta.extra = {{"trainer", "myoflow-train 0.1"}, {"note", "Grüße, ✓"}};
  m.tensors.push_back({"layer1.weight", {3, 2}, {1.0f, -2.5f, 3.25f, 0.0f, -0.0f, 1e-30f}});
  m.tensors.push_back({"layer1.bias", {3}, {0.5f, 0.25f, -1.0f}});
  m.tensors.push_back({"temperature", {}, {1.5f}});  // a scalar
  m.tensors.push_back({"empty", {0, 4}, {}});
  m.tensors.push_back({"rank8", {1, 2, 1, 1, 1, 1, 1, 2}, {1, 2, 3, 4}});
  return m;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    CHECK(e.code() == Exit::data);
    return e.what();
  }
  FAIL("no error");
  return {};
}

bool contains(const std::string& s, std::string_view words) { return s.find(words) != std::string::npos; }

}  // namespace

TEST_SUITE("model.model_file") {

TEST_CASE("the reference CRC-32 gives the standard check value 0xCBF43926 for 123456789") {
  const std::string s = "123456789";
  CHECK(reference_crc32(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()) == 0xCBF43926u);
}

TEST_CASE("serialize then parse gives back every metadata field and tensor, bit for bit") {
  const ModelFile m = sample_model();
  const auto bytes = serialize(m);
  const ModelFile back = parse(bytes, "memory");
  CHECK(back.origin == "memory");
  CHECK(back.meta.architecture == m.meta.architecture);
  CHECK(back.meta.class_names == m.meta.class_names);
  CHECK(back.meta.n_classes() == 11);
  CHECK(back.meta.feature_set == m.meta.feature_set);
  CHECK(back.meta.feature_params == m.meta.feature_params);
  CHECK(back.meta.filter_mode == m.meta.filter_mode);
  CHECK(back.meta.window_ms == m.meta.window_ms);
  CHECK(back.meta.hop_ms == m.meta.hop_ms);
  CHECK(back.meta.n_channels == m.meta.n_channels);
  CHECK(back.meta.sample_rate_hz == m.meta.sample_rate_hz);
  CHECK(back.meta.training_data == m.meta.training_data);
  CHECK(back.meta.created_utc == m.meta.created_utc);
  CHECK(back.meta.model_version == 42);
  CHECK(back.meta.extra == m.meta.extra);
  REQUIRE(back.meta.find_extra("trainer") != nullptr);
  CHECK(*back.meta.find_extra("trainer") == "myoflow-train 0.1");
  CHECK(back.meta.find_extra("classes") == nullptr);
  REQUIRE(back.tensors.size() == m.tensors.size());
  for (std::size_t i = 0; i < m.tensors.size(); ++i) {
    CHECK(back.tensors[i].name == m.tensors[i].name);
    CHECK(back.tensors[i].shape == m.tensors[i].shape);
    REQUIRE(back.tensors[i].values.size() == m.tensors[i].values.size());
    for (std::size_t k = 0; k < m.tensors[i].values.size(); ++k)
      CHECK(std::bit_cast<std::uint32_t>(back.tensors[i].values[k]) == std::bit_cast<std::uint32_t>(m.tensors[i].values[k]));
  }
  CHECK(back.parameter_count() == 6 + 3 + 1 + 0 + 4);
  CHECK(serialize(back) == bytes);  // deterministic, and parse loses nothing serialize writes
}

TEST_CASE("the bytes follow the documented layout: magic, version 1, total_bytes, key/value pairs, tensors, CRC-32") {
  ModelFile m;
  m.meta.architecture = "lda";
  m.meta.class_names = {"rest", "fist"};
  m.meta.feature_params = {{"wamp_threshold", "10"}};
  m.meta.window_ms = 200;
  m.meta.model_version = 7;
  m.tensors.push_back({"w", {2}, {1.5f, -2.0f}});
  const auto b = serialize(m);
  Walk w{b};
  REQUIRE(b.size() > 8);
  CHECK(std::string(b.begin(), b.begin() + 8) == "MYOFLOWM");
  w.at = 8;
  CHECK(w.u32() == 1);
  CHECK(w.u64() == b.size());
  const std::uint32_t n_meta = w.u32();
  std::vector<std::pair<std::string, std::string>> kv;
  for (std::uint32_t i = 0; i < n_meta; ++i) {
    std::string k = w.text();
    kv.emplace_back(std::move(k), w.text());
  }
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"architecture", "lda"}, {"classes", "2"},      {"class.0", "rest"},       {"class.1", "fist"},
      {"feature_set", ""},     {"feature.wamp_threshold", "10"},                 {"filter", "streaming"},
      {"window_ms", "200"},    {"hop_ms", "0"},       {"n_channels", "0"},       {"sample_rate_hz", "0"},
      {"training_data", ""},   {"created_utc", ""},   {"model_version", "7"}};
  CHECK(kv == expected);
  CHECK(w.u32() == 1);  // n_tensors
  CHECK(w.text() == "w");
  CHECK(w.u32() == 1);  // rank
  CHECK(w.u32() == 2);  // dim 0
  CHECK(std::bit_cast<float>(w.u32()) == 1.5f);
  CHECK(std::bit_cast<float>(w.u32()) == -2.0f);
  CHECK(w.at == b.size() - 4);
  CHECK(w.u32() == reference_crc32(b.data(), b.size() - 4));
}

TEST_CASE("every truncation, from 0 bytes to one byte short, is refused as truncated or not a model file") {
  const auto b = serialize(sample_model());
  for (std::size_t n = 0; n < b.size(); ++n) {
    const std::string e = error_of([&] { parse(std::span(b).first(n), "cut.myom"); });
    CHECK_MESSAGE((contains(e, "cut.myom: truncated") || contains(e, "cut.myom: not a myoflow model file") ||
                   contains(e, "cut.myom: empty")),
                  n, ": ", e);
  }
  auto longer = b;
  longer.push_back(0);
  CHECK(contains(error_of([&] { parse(longer, "long.myom"); }), "1 bytes after its end"));
}

TEST_CASE("2000 random corruptions of 1 to 4 bytes are all refused, with a checksum mismatch once past the header") {
  const auto b = serialize(sample_model());
  std::mt19937 rng(20250131);
  std::uniform_int_distribution<std::size_t> where(0, b.size() - 1);
  std::uniform_int_distribution<int> how_many(1, 4), bit(0, 7);
  int checksum = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    auto c = b;
    bool header = false;
    for (int k = how_many(rng); k > 0; --k) {
      const std::size_t at = where(rng);
      c[at] ^= static_cast<std::uint8_t>(1u << bit(rng));
      header |= at < 20;
    }
    if (c == b) continue;
    const std::string e = error_of([&] { parse(c, "flipped.myom"); });
    CHECK(contains(e, "flipped.myom: "));
    if (!header) {
      CHECK_MESSAGE(contains(e, "checksum mismatch"), e);
      ++checksum;
    }
  }
  CHECK(checksum > 1500);
}

TEST_CASE("corruptions behind a recomputed checksum give an Error or a valid model, never a crash or an overread") {
  const auto b = serialize(sample_model());
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> where(20, b.size() - 5);  // the body, not header or CRC
  std::uniform_int_distribution<int> byte(0, 255);
  int refused = 0, parsed = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    auto c = b;
    const std::size_t at = where(rng);
    c[at] = static_cast<std::uint8_t>(byte(rng));
    if (trial % 3 == 0) put_u32(c, at & ~std::size_t{3}, 0xffffffffu);  // a huge length or count somewhere
    if (at + 4 < c.size() - 4 && trial % 5 == 0) c[at + 1] ^= 0x80;
    reseal(c);
    try {
      const ModelFile m = parse(c, "resealed.myom");
      CHECK_NOTHROW(parse(serialize(m), "again"));  // whatever parses is a consistent model
      ++parsed;
    } catch (const Error& e) {
      CHECK_MESSAGE(contains(e.what(), "resealed.myom: malformed model file"), e.what());
      ++refused;
    }
  }
  MESSAGE(refused, " refused, ", parsed, " parsed (a changed name or weight is still a valid model)");
  CHECK(refused > 1000);
}

TEST_CASE("a wrong magic, another format version, a length beyond the data and a NaN weight are refused by name") {
  auto b = serialize(sample_model());
  SUBCASE("magic") {
    b[0] = 'X';
    CHECK(contains(error_of([&] { parse(b, "a.npy"); }), "a.npy: not a myoflow model file: it starts with \"XYOFLOWM\""));
  }
  SUBCASE("format version 2") {
    put_u32(b, 8, 2);
    const std::string e = error_of([&] { parse(b, "new.myom"); });
    CHECK(contains(e, "new.myom: model file format version 2, this myoflow reads version 1"));
  }
  SUBCASE("a key longer than 256 bytes and a value past the end") {
    put_u32(b, 24, 0x7fffffff);  // the first key's length
    reseal(b);
    CHECK(contains(error_of([&] { parse(b, "k.myom"); }), "k.myom: malformed model file"));
    CHECK(contains(error_of([&] { parse(b, "k.myom"); }), "metadata key 0 at byte 24 claims 2147483647 bytes, at most 256"));
    b = serialize(sample_model());
    put_u32(b, 24 + 4 + 12, 0x7fffffff);  // the length of the value of "architecture"
    reseal(b);
    CHECK(contains(error_of([&] { parse(b, "v.myom"); }),
                   "metadata value 'architecture' at byte 44 needs 2147483647 bytes, only"));
  }
  SUBCASE("a NaN weight") {
    const std::size_t second_value = b.size() - 4 - 4 * 4 + 4;  // the last tensor, rank8, ends in 4 values
    put_u32(b, second_value, std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN()));
    reseal(b);
    CHECK(contains(error_of([&] { parse(b, "nan.myom"); }), "tensor 'rank8' holds nan at flat index 1"));
  }
}

TEST_CASE("serialize refuses what parse would refuse: count mismatch, duplicates, rank 9, NaN, a clashing extra key") {
  SUBCASE("values do not fill the shape") {
    ModelFile m = sample_model();
    m.tensors[0].values.pop_back();
    CHECK(contains(error_of([&] { serialize(m); }), "'layer1.weight' has shape [3, 2] (6 values) but holds 5"));
  }
  SUBCASE("duplicate tensor") {
    ModelFile m = sample_model();
    m.tensors.push_back(m.tensors[1]);
    CHECK(contains(error_of([&] { serialize(m); }), "'layer1.bias' appears twice"));
  }
  SUBCASE("rank 9") {
    ModelFile m = sample_model();
    m.tensors.push_back({"deep", {1, 1, 1, 1, 1, 1, 1, 1, 1}, {1}});
    CHECK(contains(error_of([&] { serialize(m); }), "rank 9"));
  }
  SUBCASE("infinite weight") {
    ModelFile m = sample_model();
    m.tensors[1].values[2] = std::numeric_limits<float>::infinity();
    CHECK(contains(error_of([&] { serialize(m); }), "'layer1.bias' holds inf at flat index 2"));
  }
  SUBCASE("extra key clashes") {
    ModelFile m = sample_model();
    m.meta.extra.emplace_back("class.3", "x");
    CHECK(contains(error_of([&] { serialize(m); }), "'class.3' clashes"));
  }
  SUBCASE("no classes, no architecture, negative hop") {
    ModelFile m = sample_model();
    m.meta.class_names.clear();
    CHECK(contains(error_of([&] { serialize(m); }), "no classes"));
    m = sample_model();
    m.meta.architecture.clear();
    CHECK(contains(error_of([&] { serialize(m); }), "architecture is empty"));
    m = sample_model();
    m.meta.hop_ms = -1;
    CHECK(contains(error_of([&] { serialize(m); }), "hop_ms is -1"));
  }
}

TEST_CASE("tensor() names the origin, the tensor and both shapes when a shape does not match") {
  ModelFile m = parse(serialize(sample_model()), "models/dnn.myom");
  CHECK(m.tensor("layer1.bias", {3}).values[2] == -1.0f);
  CHECK(contains(error_of([&] { m.tensor("layer1.bias", {4}); }),
                 "models/dnn.myom: tensor 'layer1.bias' has shape [3], expected [4]"));
  CHECK(contains(error_of([&] { m.tensor("layer2.bias", {3}); }), "models/dnn.myom: the tsd-dnn model has no tensor 'layer2.bias'"));
  CHECK(m.find("temperature") != nullptr);
  CHECK(m.find("nothing") == nullptr);
}

TEST_CASE("save writes atomically and load reads it back, and a missing file is an Error naming the path") {
  const auto dir = std::filesystem::temp_directory_path() / ("myoflow-model-file-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "m.myom";
  save(sample_model(), path);
  CHECK_FALSE(std::filesystem::exists(dir / "m.myom.tmp"));
  const ModelFile back = load(path);
  CHECK(back.origin == path.string());
  CHECK(serialize(back) == serialize(sample_model()));
  {  // cut the file on disk: load reports it with the path
    std::filesystem::resize_file(path, std::filesystem::file_size(path) - 3);
    CHECK(contains(error_of([&] { load(path); }), path.string() + ": truncated model file"));
  }
  CHECK(contains(error_of([&] { load(dir / "absent.myom"); }), (dir / "absent.myom").string() + ": cannot read"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a 205,645-parameter model, the ConvNet's size, fits a 1 MiB ModelUpdate payload") {
  ModelFile m = sample_model();
  m.tensors.push_back({"all", {205645}, std::vector<float>(205645, 0.5f)});
  CHECK(serialize(m).size() < 1048576);
}

TEST_CASE("load refuses a model file that another user could have written, unless allowed explicitly") {
  namespace fs = std::filesystem;
  const auto dir = fs::temp_directory_path() / ("myoflow-model-trust-test-" + std::to_string(::getpid()));
  fs::create_directories(dir / "safe");
  fs::permissions(dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec);
  const auto path = dir / "safe" / "m.myom";
  save(sample_model(), path);
  CHECK(load(path).origin == path.string());  // ours, in folders only we (and root) may write: loads

  SUBCASE("a file everyone may write") {
    fs::permissions(path, fs::perms::others_write, fs::perm_options::add);
    CHECK(contains(error_of([&] { load(path); }), path.string() + ": refusing an untrusted model file (everyone may write it)"));
    CHECK(load(path, Trust::any).origin == path.string());
    ::setenv("MYOFLOW_ALLOW_UNTRUSTED_MODELS", "1", 1);
    CHECK(load(path).origin == path.string());
    ::unsetenv("MYOFLOW_ALLOW_UNTRUSTED_MODELS");
  }
  SUBCASE("a folder above it everyone may write, without the sticky bit; with it, the file is safe") {
    fs::permissions(dir / "safe", fs::perms::others_write, fs::perm_options::add);
    CHECK(contains(error_of([&] { load(path); }), "its folder " + (dir / "safe").string() + " is not safe (everyone may write it)"));
    fs::permissions(dir / "safe", fs::perms::sticky_bit, fs::perm_options::add);
    CHECK(load(path).origin == path.string());
  }
  SUBCASE("a symlink in a safe folder to a file in an unsafe one") {
    fs::create_directories(dir / "open");
    fs::permissions(dir / "open", fs::perms::all);
    save(sample_model(), dir / "open" / "m.myom");
    fs::create_symlink(dir / "open" / "m.myom", dir / "safe" / "link.myom");
    CHECK(contains(error_of([&] { load(dir / "safe" / "link.myom"); }), "is not safe"));
  }
  SUBCASE("a file of another user") {
    if (::geteuid() == 0) {
      REQUIRE(::chown(path.c_str(), 4243, 4243) == 0);
      CHECK(contains(error_of([&] { load(path); }), "refusing an untrusted model file (it belongs to user 4243)"));
    }
  }
  fs::remove_all(dir);
}

}  // TEST_SUITE
