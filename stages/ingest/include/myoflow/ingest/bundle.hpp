#pragma once
// Bundles: a list of recordings in one compact, lossless file. The repository ships one,
// data/bundled/3dc-participant1.myob (3DC Participant1, train and test, 88 recordings; see
// data/bundled/SOURCE.md), so the demo and the tests run on real EMG on a fresh clone.
// `myoflow-bundle <3dc-root> <participant> <out>` makes one from a 3DC tree.
//
// Format, version 1, every number little-endian:
//
//   "MYOFLOWB" (8 bytes)  u32 version = 1  u32 n_recordings
//   per recording, in order:
//     u32 origin_bytes, origin (UTF-8, e.g. "Participant1/train/EMG/3dc_EMG_gesture_0_0.txt")
//     u32 session_id  u32 recording_id  u32 n_channels  f64 sample_rate_hz  u64 n_samples
//     u32 encoding     1 = integer samples, 2 = any float32 samples
//     u32 n_runs, then n_runs x (i32 label, u32 count): the labels run-length coded, counts sum to n_samples
//     u32 text_crc32   encoding 1: CRC-32 of canonical_3dc_text() of the recording, i.e. of the
//                      original 3DC file; encoding 2: 0
//     u32 samples_crc32  CRC-32 of the float32 samples [sample][channel] as little-endian bytes
//     u32 header_crc32   CRC-32 of this recording's bytes from origin_bytes to samples_crc32
//     u64 payload_bytes, then payload: one zlib (RFC 1950) stream of the residual planes
//
//   Residuals, per channel c over samples s (x[-1] = 0): encoding 1 takes x = the sample as int32
//   and r = zigzag(x[s] - x[s-1]) = (d << 1) ^ (d >> 31); encoding 2 takes x = the float32 bit
//   pattern and r = x[s] XOR x[s-1]. The u32 residuals, [channel][sample], are stored as 4 byte
//   planes: every residual's least-significant byte, then every second byte, and so on, so the
//   mostly-zero high bytes of small residuals compress to almost nothing. CRC-32 is zlib's (the
//   same as Python's zlib.crc32).
//
// Reading checks every length against the file size, header_crc32, the zlib stream, and
// samples_crc32: a truncated or corrupt bundle throws Error(Exit::data) naming the file, the
// recording and what is wrong. A BundleReader holds the whole file in memory (read once);
// read() is const and safe to call from several threads at once.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/ingest/recording.hpp"
#include "myoflow/ingest/source.hpp"

namespace myoflow::ingest {

inline constexpr std::uint32_t bundle_version = 1;

/// Writes recordings to a bundle. Integer-valued recordings (|x| <= 2^24, as 3DC) use encoding 1,
/// any other finite float32 data encoding 2. Throws Error(Exit::data) on I/O failure or a
/// recording whose samples or labels do not match its n_channels.
void write_bundle(const std::vector<Recording>& recordings, const std::string& path);

/// One recording's header, as stored.
struct BundleEntry {
  std::string origin;
  std::uint32_t session_id = 0;
  std::uint32_t recording_id = 0;
  std::uint32_t n_channels = 0;
  double sample_rate_hz = 0.0;
  std::uint64_t n_samples = 0;
  std::uint32_t encoding = 0;
  std::uint32_t text_crc32 = 0;
  std::uint32_t samples_crc32 = 0;
};

/// Reads the index of a bundle at construction (headers only), decodes one recording on demand.
class BundleReader {
 public:
  explicit BundleReader(std::string path);  // throws Error(Exit::data)
  ~BundleReader();
  BundleReader(BundleReader&&) noexcept;
  BundleReader& operator=(BundleReader&&) noexcept;

  const std::string& path() const noexcept;
  const std::vector<BundleEntry>& entries() const noexcept;
  /// Decodes recording i and checks samples_crc32. Its origin is "<bundle path>#<stored origin>".
  Recording read(std::size_t i) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Decodes every recording of a bundle.
std::vector<Recording> read_bundle(const std::string& path);

/// The 3DC text form of an integer recording: decimal integers, ',' between channels, '\n'
/// between samples, no newline after the last (the 3DC files are exactly this). Throws
/// Error(Exit::data) if a sample is not an integer.
std::string canonical_3dc_text(const Recording& recording);

/// The CRC-32 of bytes (runtime/crc32.hpp).
std::uint32_t crc32_of(std::string_view bytes) noexcept;

/// Where `bundled:` looks without a path: $MYOFLOW_BUNDLED if set and not empty, else
/// <source tree>/data/bundled/3dc-participant1.myob (compiled in).
std::string default_bundle_path();

/// Which recordings of a bundle `bundled:` yields, by the 3DC numbering (session_id 0 = train,
/// 1 = test; recording_id = 1000 * session_id + 100 * cycle + gesture). Unset: all.
struct BundleSelection {
  std::optional<std::vector<std::string>> splits;
  std::optional<std::vector<std::uint32_t>> cycles;
  std::optional<std::vector<std::uint32_t>> gestures;
  Order order = Order::protocol;  // protocol: as listed, else the bundle's order; shuffled as for 3dc
  std::uint64_t seed = 1;
};

std::unique_ptr<Source> open_bundled(const std::string& path, const BundleSelection& selection);

}  // namespace myoflow::ingest
