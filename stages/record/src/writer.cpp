// The recording writer (writer.hpp).

#include "myoflow/record/writer.hpp"

#include <cmath>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <random>

#include "myoflow/record/segments.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/crc32.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::record {
namespace {

bool parse_u64(std::string_view s, std::uint64_t& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && ec == std::errc{} && end == s.data() + s.size();
}

template <std::size_t N> void put_name(char (&dst)[N], const std::string& s) {
  std::memset(dst, 0, N);
  std::memcpy(dst, s.data(), std::min(s.size(), N - 1));
}

std::int64_t realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

FsyncPolicy parse_fsync(std::string_view text) {
  FsyncPolicy p;
  std::uint64_t n = 0;
  if (text == "none") {
    p.mode = FsyncPolicy::Mode::none;
  } else if (text.rfind("every:", 0) == 0 && parse_u64(text.substr(6), n) && n >= 1 && n <= 1'000'000) {
    p.mode = FsyncPolicy::Mode::every;
    p.every = static_cast<std::uint32_t>(n);
  } else if (text.rfind("interval:", 0) == 0 && parse_u64(text.substr(9), n) && n >= 1 && n <= 3'600'000) {
    p.mode = FsyncPolicy::Mode::interval;
    p.interval_ns = static_cast<std::int64_t>(n) * 1'000'000;
  } else {
    throw Error(Exit::usage, "fsync={} is not one of none, every:<n> (n messages, 1..1000000), interval:<ms> "
                "(1..3600000)", text);
  }
  return p;
}

std::string format_fsync(const FsyncPolicy& p) {
  switch (p.mode) {
    case FsyncPolicy::Mode::none: return "none";
    case FsyncPolicy::Mode::every: return fmt::format("every:{}", p.every);
    case FsyncPolicy::Mode::interval: return fmt::format("interval:{}", p.interval_ns / 1'000'000);
  }
  return "?";
}

std::uint64_t mebibytes(double mb, std::string_view what) {
  if (!(mb >= 0) || !std::isfinite(mb)) throw Error(Exit::usage, "{}={} must be a size in MiB, 0 or more", what, mb);
  return static_cast<std::uint64_t>(mb * 1024 * 1024);
}

Writer::Writer(WriterConfig cfg, std::vector<StreamSpec> streams) : cfg_(std::move(cfg)), streams_(std::move(streams)) {
  if (streams_.empty() || streams_.size() > max_streams)
    throw Error(Exit::usage, "a recording needs 1..{} streams, not {}", max_streams, streams_.size());
  check_segment_name(cfg_.name);
  if (cfg_.index_every < 1 || cfg_.index_every > max_index_every)
    throw Error(Exit::usage, "index_every={} is outside 1..{}", cfg_.index_every, max_index_every);
  if (!(cfg_.rotate_s >= 0) || !std::isfinite(cfg_.rotate_s))
    throw Error(Exit::usage, "rotate_s={} must be a number of seconds, 0 or more", cfg_.rotate_s);
  std::size_t largest = 0;
  for (const auto& s : streams_) {
    if (s.topic.empty() || s.topic.size() >= name_bytes || s.type.empty() || s.type.size() >= name_bytes)
      throw Error(Exit::usage, "stream '{}' of type '{}': names must be 1..{} characters", s.topic, s.type, name_bytes - 1);
    if (s.type_bytes == 0 || s.type_bytes > max_payload_bytes)
      throw Error(Exit::usage, "stream '{}': type size {} is outside 1..{}", s.topic, s.type_bytes, max_payload_bytes);
    largest = std::max<std::size_t>(largest, s.type_bytes);
  }
  const std::size_t index_payload = sizeof(IndexFixed) + static_cast<std::size_t>(cfg_.index_every) * sizeof(IndexEntry);
  const std::size_t trailer_payload = sizeof(TrailerFixed) + streams_.size() * sizeof(StreamCount);
  header_payload_.resize(sizeof(HeaderFixed) + streams_.size() * sizeof(StreamDesc) + cfg_.text.size());
  if (header_payload_.size() > max_payload_bytes)
    throw Error(Exit::usage, "the recording's description is {} bytes; at most {} fit in a header",
                header_payload_.size(), max_payload_bytes);
  buffer_.resize(record_bytes(std::max<std::size_t>({largest, index_payload, trailer_payload, header_payload_.size()})));
  pending_.reserve(static_cast<std::size_t>(cfg_.index_every));
  counts_.assign(streams_.size(), StreamCount{});

  std::error_code ec;
  std::filesystem::create_directories(cfg_.dir, ec);
  if (ec) throw Error(Exit::unavailable, "recording folder {}: cannot create it: {}", cfg_.dir, ec.message());
  for (const auto& f : list_segments(cfg_.dir, cfg_.name)) next_segment_ = std::max(next_segment_, f.segment + 1);
  std::random_device rd;
  recording_id_ = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^ static_cast<std::uint64_t>(realtime_ns());
  open_segment(runtime::now_ns());
}

Writer::~Writer() {
  try {
    close();
  } catch (const std::exception& e) {
    log::error("recording {}: closing it failed: {}", path_, e.what());
  }
}

void Writer::open_segment(std::int64_t now_mono_ns) {
  path_ = segment_path(cfg_.dir, cfg_.name, next_segment_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(Exit::unavailable, "recording segment {}: cannot create it: {}", path_, std::strerror(errno));
  try {
    start_segment(now_mono_ns);
  } catch (...) {
    // A segment without its whole header holds nothing: remove it, and the next append tries again.
    ::close(fd_);
    fd_ = -1;
    ::unlink(path_.c_str());
    --stats_.segments;
    throw;
  }
  ++next_segment_;
}

void Writer::start_segment(std::int64_t now_mono_ns) {
  // The new file's name is in the folder only once the folder itself is synced.
  if (const int dfd = ::open(cfg_.dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  size_ = 0;
  records_ = 0;
  seg_messages_ = 0;
  last_index_ = no_offset;
  pending_.clear();
  for (auto& c : counts_) c.messages = 0;
  opened_ns_ = now_mono_ns;
  last_sync_ns_ = now_mono_ns;
  ++stats_.segments;

  if (::write(fd_, file_magic, preamble_bytes) != static_cast<ssize_t>(preamble_bytes))
    throw Error(Exit::unavailable, "recording segment {}: cannot write: {}", path_, std::strerror(errno));
  size_ = preamble_bytes;
  HeaderFixed h{};
  h.format_version = format_version;
  h.n_streams = static_cast<std::uint32_t>(streams_.size());
  h.recording_id = recording_id_;
  h.segment = next_segment_;
  h.text_bytes = static_cast<std::uint32_t>(cfg_.text.size());
  h.first_message = stats_.messages;
  h.created_unix_ns = realtime_ns();
  unsigned char* p = header_payload_.data();
  std::memcpy(p, &h, sizeof h);
  p += sizeof h;
  for (const auto& s : streams_) {
    StreamDesc d{};
    put_name(d.topic, s.topic);
    put_name(d.type, s.type);
    d.type_bytes = s.type_bytes;
    d.schema_version = s.schema_version;
    std::memcpy(p, &d, sizeof d);
    p += sizeof d;
  }
  std::memcpy(p, cfg_.text.data(), cfg_.text.size());
  write_record(Kind::header, 0, header_payload_.data(), header_payload_.size(), nullptr, 0, h.created_unix_ns);
}

void Writer::write_record(Kind kind, std::uint32_t stream, const void* a, std::size_t an, const void* b,
                          std::size_t bn, std::int64_t t_ns, std::uint16_t flags) {
  const std::size_t payload = an + bn;
  const std::size_t total = record_bytes(payload);
  RecordHead h{};
  h.magic = record_magic;
  h.kind = static_cast<std::uint16_t>(kind);
  h.flags = flags;
  h.stream = stream;
  h.payload_bytes = static_cast<std::uint32_t>(payload);
  h.number = records_;
  h.t_ns = t_ns;
  h.head_crc = runtime::crc32_ieee(0, &h, offsetof(RecordHead, head_crc));
  unsigned char* p = buffer_.data();
  std::memcpy(p, &h, sizeof h);
  if (an > 0) std::memcpy(p + head_bytes, a, an);
  if (bn > 0) std::memcpy(p + head_bytes + an, b, bn);
  std::memset(p + head_bytes + payload, 0, padded(payload) - payload);
  RecordTail t{runtime::crc32_ieee(0, p + head_bytes, padded(payload)), static_cast<std::uint32_t>(total)};
  std::memcpy(p + head_bytes + padded(payload), &t, sizeof t);

  std::size_t done = 0;
  while (done < total) {
    const ssize_t n = ::write(fd_, p + done, total - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    const int err = n < 0 ? errno : ENOSPC;
    // Cut back to the last whole record so the file stays readable to its end.
    if (done > 0 && ::ftruncate(fd_, static_cast<off_t>(size_)) == 0) (void)::lseek(fd_, static_cast<off_t>(size_), SEEK_SET);
    ++stats_.write_errors;
    throw Error(Exit::unavailable, "recording segment {}: writing {} bytes at offset {} failed: {}", path_, total, size_,
                std::strerror(err));
  }
  size_ += total;
  stats_.bytes += total;
  ++records_;
}

void Writer::append(std::uint32_t stream, const void* message, std::uint32_t bytes, std::int64_t t_ns,
                    std::int64_t now_mono_ns, std::uint16_t flags) {
  if (stream >= streams_.size() || bytes > streams_[stream].type_bytes)
    throw Error(Exit::software, "recording: stream {} with {} bytes does not fit the stream table", stream, bytes);
  if (fd_ < 0) open_segment(now_mono_ns);
  if (seg_messages_ > 0) {
    if (cfg_.rotate_s > 0 && now_mono_ns - opened_ns_ >= static_cast<std::int64_t>(cfg_.rotate_s * 1e9)) {
      close_segment(CloseReason::rotate_time);
      open_segment(now_mono_ns);
    } else if (cfg_.rotate_bytes > 0 && size_ + record_bytes(bytes) + record_bytes(sizeof(IndexFixed) + pending_.size() * sizeof(IndexEntry)) +
                                              record_bytes(sizeof(TrailerFixed) + streams_.size() * sizeof(StreamCount)) >
                                          cfg_.rotate_bytes) {
      close_segment(CloseReason::rotate_size);
      open_segment(now_mono_ns);
    }
  }
  const std::uint64_t offset = size_;
  write_record(Kind::message, stream, message, bytes, nullptr, 0, t_ns, flags);
  std::uint64_t seq = 0;  // where the reader finds it too (reader.cpp)
  if (bytes >= offsetof(msg::Header, seq) + sizeof seq)
    std::memcpy(&seq, static_cast<const unsigned char*>(message) + offsetof(msg::Header, seq), sizeof seq);
  pending_.push_back({offset, seq, t_ns, stream, bytes});
  ++seg_messages_;
  ++counts_[stream].messages;
  ++stats_.messages;
  ++unsynced_;
  if (pending_.size() == static_cast<std::size_t>(cfg_.index_every)) write_index();
  if (cfg_.fsync.mode == FsyncPolicy::Mode::every && unsynced_ >= cfg_.fsync.every) sync(now_mono_ns);
  else if (cfg_.fsync.mode == FsyncPolicy::Mode::interval && now_mono_ns - last_sync_ns_ >= cfg_.fsync.interval_ns)
    sync(now_mono_ns);
}

void Writer::tick(std::int64_t now_mono_ns) {
  if (fd_ < 0) return;
  if (cfg_.rotate_s > 0 && seg_messages_ > 0 && now_mono_ns - opened_ns_ >= static_cast<std::int64_t>(cfg_.rotate_s * 1e9)) {
    close_segment(CloseReason::rotate_time);
    open_segment(now_mono_ns);
    return;
  }
  if (cfg_.fsync.mode == FsyncPolicy::Mode::interval && unsynced_ > 0 && now_mono_ns - last_sync_ns_ >= cfg_.fsync.interval_ns)
    sync(now_mono_ns);
}

void Writer::set_losses(std::uint32_t stream, std::uint64_t input_gaps, std::uint64_t input_dropped) noexcept {
  if (stream >= counts_.size()) return;
  counts_[stream].input_gaps = input_gaps;
  counts_[stream].input_dropped = input_dropped;
}

void Writer::write_index() {
  if (pending_.empty()) return;
  IndexFixed f{};
  f.prev_index = last_index_;
  f.first_message = seg_messages_ - pending_.size();
  f.n_entries = static_cast<std::uint32_t>(pending_.size());
  const std::uint64_t offset = size_;
  write_record(Kind::index, 0, &f, sizeof f, pending_.data(), pending_.size() * sizeof(IndexEntry), realtime_ns());
  last_index_ = offset;
  pending_.clear();
}

void Writer::sync(std::int64_t now_mono_ns) {
  const std::int64_t t0 = runtime::now_ns();
  if (::fdatasync(fd_) != 0) {
    ++stats_.write_errors;
    throw Error(Exit::unavailable, "recording segment {}: fdatasync failed: {}", path_, std::strerror(errno));
  }
  const std::int64_t t1 = runtime::now_ns();
  stats_.max_sync_ns = std::max(stats_.max_sync_ns, t1 - t0);
  ++stats_.syncs;
  stats_.synced_messages = stats_.messages;
  unsynced_ = 0;
  last_sync_ns_ = now_mono_ns;
}

void Writer::close_segment(CloseReason why) {
  write_index();
  TrailerFixed t{};
  t.last_index = last_index_;
  t.n_messages = seg_messages_;
  t.n_streams = static_cast<std::uint32_t>(streams_.size());
  t.reason = static_cast<std::uint32_t>(why);
  write_record(Kind::trailer, 0, &t, sizeof t, counts_.data(), counts_.size() * sizeof(StreamCount), realtime_ns());
  sync(runtime::now_ns());
  ::close(fd_);
  fd_ = -1;
}

void Writer::close() {
  if (fd_ < 0) return;
  close_segment(CloseReason::close);
}

}  // namespace myoflow::record
