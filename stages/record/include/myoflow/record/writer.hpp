#pragma once
// Writer: appends messages of one or more streams to a folder of recording segments
// (<dir>/<name>-<segment:06>.myorec, format.hpp, docs/record.md). Append-only: a byte once
// written is never rewritten, so a crash can only cut the tail short, and the reader detects
// and reports that tail instead of misreading it.
//
//   record::Writer w({.dir = "rec", .fsync = record::parse_fsync("every:1")}, {{"raw", "SampleBlock", sizeof(msg::SampleBlock), msg::schema_version}});
//   w.append(0, &block, sizeof block, now_unix_ns(), now_ns());        // one write(2) per message
//   w.tick(now_ns());                                                  // between messages: interval fsync, rotation by time
//   w.close();                                                         // index, trailer, fdatasync
//
// Durability: what fdatasync has covered survives a power cut; what write(2) has taken
// survives a crash of the process (SIGKILL) but not of the machine. fsync policies:
//   none           never during writing (the kernel writes back when it likes);
//   every:<n>      after every n-th message (every:1: each message is durable before append returns);
//   interval:<ms>  at the first append or tick() at least ms after the previous sync.
// Close and rotation always end with fdatasync. The sync runs on the caller's thread.
//
// Rotation: a segment is closed (index, trailer with the reason) and the next one opened when
// the next message would take it past rotate_bytes, or when it has been open for rotate_s.
// Each segment has the full header, so any one of them can be read alone. A new Writer on a
// folder that holds segments of the same name continues after the highest segment number:
// nothing is ever overwritten (a respawned recorder appends a new segment).
//
// Errors: a folder or file that cannot be created throws Error(Exit::unavailable) from the
// constructor. A failed write (ENOSPC, EIO) cuts the file back to its last whole record and
// throws Error(Exit::unavailable): the caller counts the message as dropped and goes on; the
// next append tries again. No allocation after construction. Not thread-safe.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/record/format.hpp"

namespace myoflow::record {

struct FsyncPolicy {
  enum class Mode { none, every, interval } mode = Mode::interval;
  std::uint32_t every = 1;                     // every:<n>
  std::int64_t interval_ns = 1'000'000'000;    // interval:<ms>
};
/// "none" | "every:<n>" (n >= 1) | "interval:<ms>" (ms >= 1). Throws Error(Exit::usage).
FsyncPolicy parse_fsync(std::string_view text);
std::string format_fsync(const FsyncPolicy& p);

struct StreamSpec {
  std::string topic;             // 1..31 characters
  std::string type;              // topic type name, 1..31 characters
  std::uint32_t type_bytes = 0;  // sizeof the type
  std::uint32_t schema_version = 0;
};

/// The largest index record: its entries are one write, kept in memory until then.
inline constexpr std::int64_t max_index_every = 65536;

struct WriterConfig {
  std::string dir;                        // created if missing
  std::string name = "rec";               // segment file prefix: [A-Za-z0-9_.-]
  FsyncPolicy fsync;
  std::uint64_t rotate_bytes = 256u << 20;  // 0 = never by size
  double rotate_s = 0;                    // 0 = never by time; >= 0
  std::int64_t index_every = 256;         // messages per index record, 1..max_index_every
  std::string text;                       // the header's description: graph, node, parameters (docs/record.md)
};

/// MiB as bytes, for rotate_bytes; throws Error(usage) naming `what` if mb is negative or not finite.
std::uint64_t mebibytes(double mb, std::string_view what);

struct WriterStats {
  std::uint64_t messages = 0;       // appended, over all segments
  std::uint64_t bytes = 0;          // written, over all segments
  std::uint64_t synced_messages = 0;  // messages covered by the last successful fdatasync
  std::uint64_t syncs = 0;
  std::uint64_t write_errors = 0;   // appends that threw
  std::uint32_t segments = 0;       // opened so far
  std::int64_t max_sync_ns = 0;     // slowest fdatasync
};

class Writer {
 public:
  Writer(WriterConfig cfg, std::vector<StreamSpec> streams);
  ~Writer();  // close(), reporting (not throwing) a failure
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Appends one message of stream `stream` (bytes <= its type_bytes; a topic type, so its
  /// Header.seq, read for the index, is at byte 8). t_ns: CLOCK_REALTIME when it was taken.
  /// now_mono_ns: for rotate_s and the interval policy (CLOCK_MONOTONIC). Throws
  /// Error(Exit::unavailable) if it cannot be written.
  /// flags: the record head's (flag_packed_rows: a SampleBlock packed by sample_pack.hpp).
  void append(std::uint32_t stream, const void* message, std::uint32_t bytes, std::int64_t t_ns, std::int64_t now_mono_ns,
              std::uint16_t flags = 0);
  /// Interval fsync and rotation by time while no message comes.
  void tick(std::int64_t now_mono_ns);
  /// Input losses to put in the trailers (the recorder's seq gaps and write drops per stream).
  void set_losses(std::uint32_t stream, std::uint64_t input_gaps, std::uint64_t input_dropped) noexcept;
  /// Writes the last index and the trailer, fdatasyncs, closes. Idempotent. Throws Error on failure.
  void close();

  const WriterStats& stats() const noexcept { return stats_; }
  const std::string& path() const noexcept { return path_; }  // the open (or last) segment
  std::uint64_t recording_id() const noexcept { return recording_id_; }

 private:
  void open_segment(std::int64_t now_mono_ns);
  void start_segment(std::int64_t now_mono_ns);  // preamble and header of the new file
  void close_segment(CloseReason why);
  void write_record(Kind kind, std::uint32_t stream, const void* a, std::size_t an, const void* b, std::size_t bn,
                    std::int64_t t_ns, std::uint16_t flags = 0);
  void write_index();
  void sync(std::int64_t now_mono_ns);  // now: the caller's clock, for the interval policy

  WriterConfig cfg_;
  std::vector<StreamSpec> streams_;
  std::vector<StreamCount> counts_;
  std::vector<IndexEntry> pending_;  // messages since the last index record; capacity index_every
  std::vector<unsigned char> buffer_;  // one record; sized for the largest stream type
  std::vector<unsigned char> header_payload_;
  std::string path_;
  int fd_ = -1;
  std::uint32_t next_segment_ = 0;
  std::uint64_t recording_id_ = 0;
  std::uint64_t size_ = 0;           // bytes of the open segment
  std::uint64_t records_ = 0;        // records of the open segment
  std::uint64_t seg_messages_ = 0;   // messages of the open segment
  std::uint64_t last_index_ = no_offset;
  std::uint64_t unsynced_ = 0;       // messages since the last sync
  std::int64_t opened_ns_ = 0;
  std::int64_t last_sync_ns_ = 0;
  WriterStats stats_;
};

}  // namespace myoflow::record
