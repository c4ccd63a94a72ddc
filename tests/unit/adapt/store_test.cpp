// The adapt stage's session store: records replay in order after a restart, a torn last record is
// cut away (never misread), a corrupted file is quarantined with its good prefix kept, a full
// disk (the quota) leaves the file valid.

#include "myoflow/adapt/store.hpp"

#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "myoflow/runtime/process.hpp"

using namespace myoflow;
using namespace myoflow::adapt;
namespace fs = std::filesystem;

namespace {

struct Dir {
  std::string path;
  explicit Dir(const std::string& name) {
    path = (fs::temp_directory_path() / fmt::format("myoflow-store-{}-{}", name, getpid())).string();
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
};

using Records = std::vector<std::pair<std::uint8_t, std::vector<std::uint8_t>>>;

Records open_and_read(const std::string& path, StoreOpenReport* report = nullptr) {
  Records r;
  SessionStore s(path, [&](std::uint8_t t, std::span<const std::uint8_t> b) { r.emplace_back(t, std::vector<std::uint8_t>(b.begin(), b.end())); });
  if (report) *report = s.report();
  return r;
}

std::vector<std::uint8_t> payload(std::size_t n, std::uint8_t seed) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(seed + i * 7);
  return v;
}

// Writes three records of 100, 200 and 300 bytes; returns the file size after each.
std::vector<std::uint64_t> write_three(const std::string& path) {
  SessionStore s(path, [](std::uint8_t, std::span<const std::uint8_t>) {});
  std::vector<std::uint64_t> sizes{s.bytes()};
  for (std::uint8_t k = 1; k <= 3; ++k) {
    s.append(k, payload(100u * k, k));
    sizes.push_back(s.bytes());
  }
  return sizes;
}

void flip(const std::string& path, std::uint64_t at) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(at));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x5a);
  f.seekp(static_cast<std::streamoff>(at));
  f.write(&c, 1);
}

}  // namespace

TEST_CASE("adapt store CRC-32 is the IEEE one") {
  const std::string s = "123456789";
  CHECK(crc32_ieee(0, s.data(), s.size()) == 0xCBF43926u);
  CHECK(crc32_ieee(crc32_ieee(0, s.data(), 4), s.data() + 4, 5) == 0xCBF43926u);
}

TEST_CASE("adapt store replays every record in order after a restart and appends after them") {
  Dir d("resume");
  const std::string path = d.path + "/session.log";
  StoreOpenReport rep;
  CHECK(open_and_read(path, &rep).empty());
  CHECK(rep.created);
  const auto sizes = write_three(path);
  auto r = open_and_read(path, &rep);
  CHECK_FALSE(rep.created);
  CHECK_FALSE(rep.truncated);
  CHECK_FALSE(rep.quarantined);
  REQUIRE(r.size() == 3);
  for (std::uint8_t k = 1; k <= 3; ++k) {
    CHECK(r[k - 1u].first == k);
    CHECK(r[k - 1u].second == payload(100u * k, k));
  }
  CHECK(fs::file_size(path) == sizes.back());
  {
    SessionStore s(path, [](std::uint8_t, std::span<const std::uint8_t>) {});
    s.append(9, payload(5, 9));
    s.append(10, {});
  }
  r = open_and_read(path);
  REQUIRE(r.size() == 5);
  CHECK(r[3].first == 9);
  CHECK(r[4].second.empty());
}

TEST_CASE("adapt store cuts a torn last record: payload cut short, header cut short, or a failed CRC at the end") {
  Dir d("torn");
  const std::string path = d.path + "/session.log";
  for (int how = 0; how < 3; ++how) {
    fs::remove(path);
    const auto sizes = write_three(path);
    if (how == 0) fs::resize_file(path, sizes[3] - 50);           // in the last payload
    if (how == 1) fs::resize_file(path, sizes[2] + 7);            // in the last header
    if (how == 2) flip(path, sizes[3] - 1);                       // last byte of the last payload
    StoreOpenReport rep;
    const auto r = open_and_read(path, &rep);
    INFO("case " << how << ": " << rep.reason);
    CHECK(rep.truncated);
    CHECK_FALSE(rep.quarantined);
    CHECK(r.size() == 2);
    CHECK(fs::file_size(path) == sizes[2]);
    CHECK(rep.truncated_bytes == (how == 0 ? 266u : how == 1 ? 7u : 316u));
    // Appending after the cut gives a valid store again.
    {
      SessionStore s(path, [](std::uint8_t, std::span<const std::uint8_t>) {});
      s.append(4, payload(10, 4));
    }
    const auto again = open_and_read(path, &rep);
    CHECK_FALSE(rep.truncated);
    REQUIRE(again.size() == 3);
    CHECK(again[2].first == 4);
  }
}

TEST_CASE("adapt store quarantines a corrupted file and keeps the records before the damage") {
  Dir d("corrupt");
  const std::string path = d.path + "/session.log";
  const auto sizes = write_three(path);
  flip(path, sizes[1] + 16 + 20);  // inside record 2's payload: not the last record
  StoreOpenReport rep;
  const auto r = open_and_read(path, &rep);
  CHECK(rep.quarantined);
  CHECK(rep.reason.find("CRC") != std::string::npos);
  CHECK(fs::exists(rep.quarantine_path));
  CHECK(fs::file_size(rep.quarantine_path) == sizes[3]);
  REQUIRE(r.size() == 1);  // record 1 only, replayed from the quarantined file
  CHECK(r[0].second == payload(100, 1));
  const auto after = open_and_read(path, &rep);
  CHECK_FALSE(rep.quarantined);
  CHECK(after.size() == 1);

  // A file that is not a store at all.
  const std::string other = d.path + "/other.log";
  std::ofstream(other) << "this is not a session store, just text long enough";
  const auto none = open_and_read(other, &rep);
  CHECK(rep.quarantined);
  CHECK(rep.reason.find("header") != std::string::npos);
  CHECK(none.empty());

  // A record mark damaged in the middle.
  fs::remove(path);
  const auto s2 = write_three(path);
  flip(path, s2[1]);
  open_and_read(path, &rep);
  CHECK(rep.quarantined);
  CHECK(rep.reason.find("record mark") != std::string::npos);
}

TEST_CASE("adapt store reports a full disk and stays a valid store") {
  Dir d("full");
  const std::string path = d.path + "/session.log";
  std::size_t written = 0;
  {
    SessionStore s(path, [](std::uint8_t, std::span<const std::uint8_t>) {}, 1000);
    bool full = false;
    for (int i = 0; i < 20 && !full; ++i) {
      try {
        s.append(1, payload(100, 1));
        ++written;
      } catch (const StoreFull& e) {
        full = true;
        CHECK(std::string(e.what()).find("full") != std::string::npos);
      }
    }
    CHECK(full);
    CHECK(s.bytes() <= 1000);
  }
  StoreOpenReport rep;
  CHECK(open_and_read(path, &rep).size() == written);
  CHECK_FALSE(rep.truncated);
  CHECK(written == 8);  // 16 + 8 * 116 = 944 <= 1000 < 1060
}

TEST_CASE("adapt store rotation keeps the finished session and starts empty") {
  Dir d("rotate");
  const std::string path = d.path + "/session.log";
  {
    SessionStore s(path, [](std::uint8_t, std::span<const std::uint8_t>) {});
    s.append(1, payload(10, 1));
    s.rotate(d.path + "/session-1.log");
    s.append(2, payload(10, 2));
  }
  CHECK(open_and_read(d.path + "/session-1.log").size() == 1);
  const auto r = open_and_read(path);
  REQUIRE(r.size() == 1);
  CHECK(r[0].first == 2);
}
