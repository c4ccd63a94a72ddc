// The append-only session store (store.hpp).

#include "myoflow/adapt/store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "myoflow/model/model_file.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/text.hpp"

namespace myoflow::adapt {
namespace {

constexpr std::array<char, 14> file_magic = {'M', 'Y', 'O', 'F', 'L', 'O', 'W', '-', 'S', 'T', 'O', 'R', 'E', '\0'};
constexpr std::uint16_t format_version = 1;
constexpr std::size_t file_header = 16, record_header = 16;
constexpr std::uint32_t record_magic = 0x5253464du;  // "MFSR" little-endian

std::uint32_t load32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  std::memcpy(&v, p, 4);
  return v;
}

std::uint32_t record_crc(std::uint8_t type, const std::uint8_t* payload, std::size_t n) noexcept {
  return crc32_ieee(crc32_ieee(0, &type, 1), payload, n);
}

std::vector<std::uint8_t> header_bytes() {
  std::vector<std::uint8_t> h(file_header, 0);
  std::memcpy(h.data(), file_magic.data(), file_magic.size());
  std::memcpy(h.data() + file_magic.size(), &format_version, 2);
  return h;
}

void append_record(std::vector<std::uint8_t>& out, std::uint8_t type, std::span<const std::uint8_t> payload) {
  const auto n = static_cast<std::uint32_t>(payload.size());
  const std::uint32_t crc = record_crc(type, payload.data(), payload.size());
  std::uint8_t h[record_header] = {};
  std::memcpy(h, &record_magic, 4);
  std::memcpy(h + 4, &n, 4);
  std::memcpy(h + 8, &crc, 4);
  h[12] = type;
  out.insert(out.end(), h, h + record_header);
  out.insert(out.end(), payload.begin(), payload.end());
}

// "2026-12-14T13:46:27Z" -> "20261214T134627Z": safe in a file name.
std::string stamp() {
  std::string s;
  for (char c : runtime::utc_now_iso8601())
    if (c != '-' && c != ':') s += c;
  return s;
}

}  // namespace

void RecordReader::take(void* out, std::size_t n) {
  if (left() < n) throw Error(Exit::data, "store record: {} bytes left, {} wanted", left(), n);
  std::memcpy(out, b_.data() + at_, n);
  at_ += n;
}

SessionStore::SessionStore(std::string path, const OnRecord& on_record, std::uint64_t max_bytes)
    : path_(std::move(path)), max_bytes_(max_bytes) {
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) {
    report_.created = true;
    open_fresh();
    report_.bytes = size_;
    return;
  }
  std::string bytes;
  try {
    bytes = runtime::read_file(path_);
  } catch (const std::exception& e) {
    throw Error(Exit::unavailable, "session store {}: cannot read it: {}", path_, e.what());
  }
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  const std::size_t size = bytes.size();
  std::string corrupt;          // why the file is corrupted, if it is
  std::size_t good = 0;         // end of the last good record
  std::vector<std::pair<std::size_t, std::size_t>> records;  // payload offset, length
  if (size < file_header) {
    // A header cut short is a torn creation when the bytes there are a prefix of ours.
    if (std::memcmp(data, header_bytes().data(), size) != 0) corrupt = "the file header is not a store header";
  } else if (std::memcmp(data, header_bytes().data(), file_header) != 0) {
    corrupt = "the file header is not a store header (version 1)";
  } else {
    good = file_header;
    std::size_t at = file_header;
    while (at < size) {
      if (size - at < record_header) {
        report_.reason = fmt::format("the last record's header is cut short at byte {}", at);
        break;
      }
      const std::uint32_t magic = load32(data + at), n = load32(data + at + 4), crc = load32(data + at + 8);
      if (magic != record_magic) {
        corrupt = fmt::format("record {} at byte {} has no record mark", records.size(), at);
        break;
      }
      if (n > max_record) {
        corrupt = fmt::format("record {} at byte {} claims {} bytes (at most {})", records.size(), at, n, max_record);
        break;
      }
      if (size - at - record_header < n) {
        report_.reason = fmt::format("the last record (at byte {}) is cut short: {} of {} payload bytes", at,
                                     size - at - record_header, n);
        break;
      }
      const std::uint8_t type = data[at + 12];
      if (record_crc(type, data + at + record_header, n) != crc) {
        if (at + record_header + n == size) {
          report_.reason = fmt::format("the last record (at byte {}) fails its CRC: an interrupted write", at);
        } else {
          corrupt = fmt::format("record {} at byte {} fails its CRC", records.size(), at);
        }
        break;
      }
      records.emplace_back(at, n);
      at += record_header + n;
      good = at;
    }
  }

  if (!corrupt.empty()) {
    report_.quarantined = true;
    report_.reason = corrupt;
    report_.quarantine_path = path_ + ".corrupt-" + stamp();
    std::filesystem::rename(path_, report_.quarantine_path, ec);
    if (ec)
      throw Error(Exit::unavailable, "session store {} is corrupted ({}) and cannot be renamed: {}", path_, corrupt,
                  ec.message());
    log::error("session store {} is corrupted: {}; quarantined as {}, {} good records before it kept", path_, corrupt,
               report_.quarantine_path, records.size());
    open_fresh();
    std::vector<std::uint8_t> copy;
    for (const auto& [at, n] : records) copy.insert(copy.end(), data + at, data + at + record_header + n);
    write_all(copy);
    size_ += copy.size();
  } else {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) throw Error(Exit::unavailable, "session store {}: cannot open it: {}", path_, std::strerror(errno));
    if (good < size || size < file_header) {
      report_.truncated = true;
      report_.truncated_bytes = size - good;
      if (size < file_header) {
        // Torn at creation: write the header again.
        if (::ftruncate(fd_, 0) != 0)
          throw Error(Exit::unavailable, "session store {}: cannot truncate: {}", path_, std::strerror(errno));
        report_.reason = "the file header is cut short";
        ::lseek(fd_, 0, SEEK_SET);
        write_all(header_bytes());
        good = file_header;
      } else if (::ftruncate(fd_, static_cast<off_t>(good)) != 0) {
        throw Error(Exit::unavailable, "session store {}: cannot truncate the torn tail: {}", path_, std::strerror(errno));
      }
      log::warn("session store {}: {}; cut {} bytes, {} good records kept", path_, report_.reason,
                report_.truncated_bytes, records.size());
    }
    if (::lseek(fd_, static_cast<off_t>(good), SEEK_SET) < 0)
      throw Error(Exit::unavailable, "session store {}: cannot seek: {}", path_, std::strerror(errno));
    size_ = good;
  }
  for (const auto& [at, n] : records)
    on_record(data[at + 12], std::span<const std::uint8_t>(data + at + record_header, n));
  records_ = records.size();
  report_.records = records_;
  report_.bytes = size_;
}

SessionStore::~SessionStore() {
  if (fd_ >= 0) ::close(fd_);
}

void SessionStore::open_fresh() {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(Exit::unavailable, "session store {}: cannot create it: {}", path_, std::strerror(errno));
  write_all(header_bytes());
  size_ = file_header;
  records_ = 0;
}

void SessionStore::write_all(const std::vector<std::uint8_t>& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int err = w < 0 ? errno : ENOSPC;
      throw Error(Exit::unavailable, "session store {}: write failed: {}", path_, std::strerror(err));
    }
    done += static_cast<std::size_t>(w);
  }
}

void SessionStore::append(std::uint8_t type, std::span<const std::uint8_t> payload) {
  if (payload.size() > max_record)
    throw Error(Exit::software, "store record of {} bytes (at most {})", payload.size(), max_record);
  if (fd_ < 0) throw Error(Exit::unavailable, "session store {} is not open", path_);
  const std::uint64_t grown = size_ + record_header + payload.size();
  if (max_bytes_ > 0 && grown > max_bytes_)
    throw StoreFull(Exit::unavailable, "session store {}: full ({} of {} bytes quota)", path_, size_, max_bytes_);
  buffer_.clear();
  append_record(buffer_, type, payload);
  try {
    write_all(buffer_);
  } catch (const Error& e) {
    const int err = errno;
    // Cut back to the last whole record so that the file stays a valid store.
    if (::ftruncate(fd_, static_cast<off_t>(size_)) == 0) ::lseek(fd_, static_cast<off_t>(size_), SEEK_SET);
    if (err == ENOSPC || err == EDQUOT) throw StoreFull(Exit::unavailable, "{} (disk full)", e.what());
    throw;
  }
  size_ = grown;
  ++records_;
}

void SessionStore::sync() {
  if (fd_ >= 0) ::fdatasync(fd_);
}

void SessionStore::rotate(const std::string& to) {
  sync();
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  std::filesystem::rename(path_, to, ec);
  if (ec) throw Error(Exit::unavailable, "session store {}: cannot rename it to {}: {}", path_, to, ec.message());
  open_fresh();
}

}  // namespace myoflow::adapt
