#pragma once
// The adapt stage's session store: an append-only file of typed records, each with its length
// and CRC-32, so that a restart resumes with nothing lost and an interrupted write is detected,
// never misread.
//
// File layout (little-endian):
//   file header  16 bytes   "MYOFLOW-STORE\0" + u16 format version (1)
//   record       16 bytes   u32 magic 0x5253464d ("MFSR"), u32 payload length, u32 CRC-32 of
//                           (type byte, payload), u8 type, 3 zero bytes
//                + payload  `length` bytes
//
// Opening an existing file replays every record in order, and then:
//   - a torn tail (the last record's header or payload cut short, or the last record's CRC
//     wrong: what a write interrupted by a crash leaves) is truncated away and reported;
//   - anything else wrong (a bad file header, a bad magic or CRC before the last record, a
//     length beyond max_record) means the file is corrupted: it is renamed to
//     `<path>.corrupt-<utc>` (quarantined) with the reason logged and in report(), the records
//     before the damage are copied into a fresh file (so they are kept), and the store goes on.
// append() writes one record with one write(2); if it fails (ENOSPC, EIO, the quota) the file
// is cut back to the last whole record and StoreFull / Error is thrown: the caller reports it
// and carries on without storing. sync() is fdatasync. Not thread-safe.

#include <cstdint>
#include <cstring>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "myoflow/runtime/crc32.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

/// CRC-32 (IEEE 802.3, the zlib/PNG polynomial) of data, continuing from crc (0 to start).
using runtime::crc32_ieee;

/// Thrown by append() when the disk (or the store's quota) is full.
class StoreFull : public Error {
 public:
  using Error::Error;
};

struct StoreOpenReport {
  std::uint64_t records = 0;          // good records replayed
  std::uint64_t bytes = 0;            // the file's size after opening
  bool created = false;               // there was no file
  bool truncated = false;             // a torn tail was cut off
  std::uint64_t truncated_bytes = 0;
  bool quarantined = false;           // the file was corrupted and renamed
  std::string quarantine_path;
  std::string reason;                 // why it was truncated or quarantined
};

class SessionStore {
 public:
  static constexpr std::uint32_t max_record = 16u << 20;  // 16 MiB: longer is corruption
  using OnRecord = std::function<void(std::uint8_t type, std::span<const std::uint8_t> payload)>;

  /// Opens (or creates) the store at path, replaying every good record through on_record.
  /// max_bytes > 0 is a quota: an append that would grow the file beyond it throws StoreFull
  /// (what a full disk does; tests use it). Throws Error(Exit::unavailable) if the file cannot
  /// be opened or created.
  SessionStore(std::string path, const OnRecord& on_record, std::uint64_t max_bytes = 0);
  ~SessionStore();
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;

  void append(std::uint8_t type, std::span<const std::uint8_t> payload);
  void sync();
  /// Closes the file and renames it to `to` (a finished session); the store then starts empty.
  void rotate(const std::string& to);

  const StoreOpenReport& report() const noexcept { return report_; }
  const std::string& path() const noexcept { return path_; }
  std::uint64_t bytes() const noexcept { return size_; }
  std::uint64_t records() const noexcept { return records_; }

 private:
  void open_fresh();
  void write_all(const std::vector<std::uint8_t>& bytes);

  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0, records_ = 0, max_bytes_ = 0;
  StoreOpenReport report_;
  std::vector<std::uint8_t> buffer_;
};

/// A small little-endian writer/reader for record payloads.
class RecordWriter {
 public:
  template <class T> RecordWriter& put(const T& v) { return append(&v, sizeof v); }
  RecordWriter& put_floats(const float* v, std::size_t n) { return append(v, n * sizeof(float)); }
  std::vector<std::uint8_t> bytes;

 private:
  // resize + memcpy: GCC 12 misreads insert() into a new vector as an overflow (-Wstringop-overflow).
  RecordWriter& append(const void* p, std::size_t n) {
    if (n == 0) return *this;
    const std::size_t at = bytes.size();
    bytes.resize(at + n);
    std::memcpy(bytes.data() + at, p, n);
    return *this;
  }
};

class RecordReader {
 public:
  explicit RecordReader(std::span<const std::uint8_t> b) : b_(b) {}
  /// Throws Error(Exit::data) if the payload is shorter than what is read.
  template <class T> T get() {
    T v{};
    take(&v, sizeof v);
    return v;
  }
  void get_floats(float* out, std::size_t n) { take(out, n * sizeof(float)); }
  std::size_t left() const noexcept { return b_.size() - at_; }

 private:
  void take(void* out, std::size_t n);
  std::span<const std::uint8_t> b_;
  std::size_t at_ = 0;
};

}  // namespace myoflow::adapt
