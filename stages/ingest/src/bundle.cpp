#include "myoflow/ingest/bundle.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>

#include <fmt/format.h>
#include <zlib.h>

#include "list_source.hpp"
#include "myoflow/runtime/crc32.hpp"
#include "myoflow/runtime/error.hpp"

#ifndef MYOFLOW_BUNDLED_DEFAULT
#error "MYOFLOW_BUNDLED_DEFAULT (the bundled recording's path in the source tree) must be defined by the build"
#endif

namespace myoflow::ingest {

static_assert(std::endian::native == std::endian::little, "the bundle code assumes a little-endian host");

namespace {

constexpr char magic[8] = {'M', 'Y', 'O', 'F', 'L', 'O', 'W', 'B'};
constexpr std::uint32_t encoding_int = 1;
constexpr std::uint32_t encoding_float = 2;
constexpr double max_exact_int = 16'777'216.0;  // 2^24
// Guards against a corrupt header asking for absurd allocations: 2^31 values is 8 GiB of floats.
constexpr std::uint64_t max_values = std::uint64_t{1} << 31;

std::uint32_t zigzag(std::int32_t d) noexcept {
  return (static_cast<std::uint32_t>(d) << 1) ^ static_cast<std::uint32_t>(d >> 31);
}
std::int32_t unzigzag(std::uint32_t z) noexcept {
  return static_cast<std::int32_t>((z >> 1) ^ (0u - (z & 1u)));
}

template <class T> void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

bool integer_valued(const Recording& r) noexcept {
  for (float v : r.samples) {
    const auto d = static_cast<double>(v);
    // -0.0 is integral but would come back as +0.0: not bit-identical, so float encoding.
    if (!(std::abs(d) <= max_exact_int) || d != std::floor(d) || (d == 0.0 && std::signbit(d))) return false;
  }
  return true;
}

std::uint32_t samples_crc(const std::vector<float>& samples) noexcept {
  return crc32_of(std::string_view(reinterpret_cast<const char*>(samples.data()), samples.size() * sizeof(float)));
}

// Bounds-checked reads from the bundle's bytes; every failure names the file, the recording and the offset.
class Cursor {
 public:
  Cursor(const std::string& bytes, const std::string& path) : bytes_(bytes), path_(path) {}
  template <class T> T get(std::string_view field) {
    need(sizeof(T), field);
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string_view take(std::uint64_t n, std::string_view field) {
    need(n, field);
    std::string_view s(bytes_.data() + pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  std::size_t pos() const noexcept { return pos_; }
  std::size_t remaining() const noexcept { return bytes_.size() - pos_; }
  void set_recording(std::size_t i) noexcept { recording_ = i; }
  [[noreturn]] void fail(std::string_view what) const {
    throw Error(Exit::data, "{}: recording {} (byte {}): {}; the bundle is damaged: restore it (data/bundled/ in the "
                "repository, or rebuild it with myoflow-bundle)", path_, recording_, pos_, what);
  }

 private:
  void need(std::uint64_t n, std::string_view field) const {
    if (n > remaining())
      fail(fmt::format("truncated: {} needs {} bytes, {} remain of {}", field, n, remaining(), bytes_.size()));
  }
  const std::string& bytes_;
  const std::string& path_;
  std::size_t pos_ = 0;
  std::size_t recording_ = 0;
};

struct Stored {
  BundleEntry entry;
  std::vector<std::pair<std::int32_t, std::uint32_t>> runs;
  std::size_t payload_offset = 0;
  std::size_t payload_bytes = 0;
};

}  // namespace

std::uint32_t crc32_of(std::string_view bytes) noexcept { return runtime::crc32_ieee(0, bytes.data(), bytes.size()); }

std::string canonical_3dc_text(const Recording& r) {
  std::string out;
  out.reserve(r.samples.size() * 5);
  const std::size_t n = r.n_samples();
  for (std::size_t s = 0; s < n; ++s) {
    if (s > 0) out += '\n';
    for (std::uint32_t c = 0; c < r.n_channels; ++c) {
      const auto v = static_cast<double>(r.at(s, c));
      if (!(std::abs(v) <= max_exact_int) || v != std::floor(v))
        throw Error(Exit::data, "{}: sample {} channel {} is {}, not an integer: no 3DC text form", r.origin, s, c, v);
      if (c > 0) out += ',';
      out += fmt::format_int(static_cast<std::int32_t>(v)).c_str();
    }
  }
  return out;
}

void write_bundle(const std::vector<Recording>& recordings, const std::string& path) {
  std::string out;
  out.append(magic, sizeof magic);
  put<std::uint32_t>(out, bundle_version);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(recordings.size()));
  for (const Recording& r : recordings) {
    const std::size_t n = r.n_samples();
    if (r.n_channels == 0 || r.samples.size() != n * r.n_channels || r.labels.size() != n)
      throw Error(Exit::data, "{}: {} samples and {} labels do not fit {} channels; cannot bundle it", r.origin,
                  r.samples.size(), r.labels.size(), r.n_channels);
    for (std::size_t i = 0; i < r.samples.size(); ++i)
      if (!std::isfinite(r.samples[i]))
        throw Error(Exit::data, "{}: sample {} channel {} is not finite; cannot bundle it", r.origin,
                    i / r.n_channels, i % r.n_channels);
    const std::uint32_t encoding = integer_valued(r) ? encoding_int : encoding_float;

    // Residuals [channel][sample], then 4 byte planes.
    std::vector<unsigned char> planes(4 * r.samples.size());
    const std::size_t total = r.samples.size();
    for (std::uint32_t c = 0; c < r.n_channels; ++c) {
      std::uint32_t prev_bits = 0;
      std::int32_t prev_int = 0;
      for (std::size_t s = 0; s < n; ++s) {
        const float v = r.at(s, c);
        std::uint32_t res = 0;
        if (encoding == encoding_int) {
          const auto x = static_cast<std::int32_t>(v);
          res = zigzag(x - prev_int);  // |x| <= 2^24: the difference fits
          prev_int = x;
        } else {
          const auto bits = std::bit_cast<std::uint32_t>(v);
          res = bits ^ prev_bits;
          prev_bits = bits;
        }
        const std::size_t i = c * n + s;
        for (std::size_t b = 0; b < 4; ++b) planes[b * total + i] = static_cast<unsigned char>(res >> (8 * b));
      }
    }
    uLongf packed_len = compressBound(static_cast<uLong>(planes.size()));
    std::string packed(packed_len, '\0');
    const int zrc = compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_len, planes.data(),
                              static_cast<uLong>(planes.size()), 9);
    if (zrc != Z_OK) throw Error(Exit::software, "{}: zlib compress2 failed ({})", r.origin, zrc);
    packed.resize(packed_len);

    std::vector<std::pair<std::int32_t, std::uint32_t>> runs;
    for (std::int32_t l : r.labels) {
      if (!runs.empty() && runs.back().first == l && runs.back().second < std::numeric_limits<std::uint32_t>::max())
        ++runs.back().second;
      else
        runs.emplace_back(l, 1);
    }

    const std::size_t entry_start = out.size();
    put<std::uint32_t>(out, static_cast<std::uint32_t>(r.origin.size()));
    out += r.origin;
    put<std::uint32_t>(out, r.session_id);
    put<std::uint32_t>(out, r.recording_id);
    put<std::uint32_t>(out, r.n_channels);
    put<double>(out, r.sample_rate_hz);
    put<std::uint64_t>(out, n);
    put<std::uint32_t>(out, encoding);
    put<std::uint32_t>(out, static_cast<std::uint32_t>(runs.size()));
    for (const auto& [label, count] : runs) {
      put<std::int32_t>(out, label);
      put<std::uint32_t>(out, count);
    }
    put<std::uint32_t>(out, encoding == encoding_int ? crc32_of(canonical_3dc_text(r)) : 0u);
    put<std::uint32_t>(out, samples_crc(r.samples));
    put<std::uint32_t>(out, crc32_of(std::string_view(out).substr(entry_start)));
    put<std::uint64_t>(out, packed.size());
    out += packed;
  }
  // Written beside the target and renamed, so a reader never sees half a bundle.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw Error(Exit::data, "{}: cannot create the bundle (check the folder exists and is writable)", tmp);
    f.write(out.data(), static_cast<std::streamsize>(out.size()));
    f.close();
    if (!f) throw Error(Exit::data, "{}: writing the bundle failed (disk full?)", tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error(Exit::data, "{}: cannot rename to {}: {}", tmp, path, ec.message());
}

struct BundleReader::Impl {
  std::string path;
  std::string bytes;
  std::vector<Stored> stored;
  std::vector<BundleEntry> entries;
};

BundleReader::BundleReader(std::string path) : impl_(std::make_unique<Impl>()) {
  impl_->path = std::move(path);
  const std::string& p = impl_->path;
  impl_->bytes = detail::read_file(p, "bundle");
  Cursor cur(impl_->bytes, p);
  if (impl_->bytes.size() < 16 || std::memcmp(impl_->bytes.data(), magic, sizeof magic) != 0)
    throw Error(Exit::data, "{}: not a myoflow bundle (it does not start with MYOFLOWB); give a file written by "
                "write_bundle or myoflow-bundle", p);
  cur.take(sizeof magic, "magic");
  const auto version = cur.get<std::uint32_t>("version");
  if (version != bundle_version)
    throw Error(Exit::data, "{}: bundle version {}, but this build reads version {}; rebuild the bundle with this "
                "build's myoflow-bundle", p, version, bundle_version);
  const auto n = cur.get<std::uint32_t>("recording count");
  if (n > cur.remaining() / 48) cur.fail(fmt::format("{} recordings cannot fit in {} bytes", n, impl_->bytes.size()));
  for (std::uint32_t i = 0; i < n; ++i) {
    cur.set_recording(i);
    Stored s;
    BundleEntry& e = s.entry;
    const std::size_t entry_start = cur.pos();
    const auto origin_len = cur.get<std::uint32_t>("origin length");
    e.origin = std::string(cur.take(origin_len, "origin"));
    e.session_id = cur.get<std::uint32_t>("session_id");
    e.recording_id = cur.get<std::uint32_t>("recording_id");
    e.n_channels = cur.get<std::uint32_t>("n_channels");
    e.sample_rate_hz = cur.get<double>("sample_rate_hz");
    e.n_samples = cur.get<std::uint64_t>("n_samples");
    e.encoding = cur.get<std::uint32_t>("encoding");
    if (e.n_channels == 0 || e.n_samples == 0 || e.n_samples > max_values / e.n_channels)
      cur.fail(fmt::format("{} samples x {} channels is not a valid size", e.n_samples, e.n_channels));
    if (!(e.sample_rate_hz > 0.0 && std::isfinite(e.sample_rate_hz)))
      cur.fail(fmt::format("sample rate {} Hz is not valid", e.sample_rate_hz));
    if (e.encoding != encoding_int && e.encoding != encoding_float)
      cur.fail(fmt::format("encoding {} is unknown (1 = integer, 2 = float)", e.encoding));
    const auto n_runs = cur.get<std::uint32_t>("label run count");
    if (n_runs > cur.remaining() / 8) cur.fail(fmt::format("{} label runs cannot fit", n_runs));
    std::uint64_t covered = 0;
    s.runs.resize(n_runs);
    for (auto& [label, count] : s.runs) {
      label = cur.get<std::int32_t>("label");
      count = cur.get<std::uint32_t>("label count");
      // -1 is "unknown"; anything below is no label, and downstream would take it for a class.
      if (label < -1) cur.fail(fmt::format("label {} is below -1 (-1 = unknown)", label));
      covered += count;
    }
    if (covered != e.n_samples)
      cur.fail(fmt::format("the label runs cover {} samples, the recording has {}", covered, e.n_samples));
    e.text_crc32 = cur.get<std::uint32_t>("text_crc32");
    e.samples_crc32 = cur.get<std::uint32_t>("samples_crc32");
    const std::uint32_t header_crc = crc32_of(std::string_view(impl_->bytes).substr(entry_start, cur.pos() - entry_start));
    if (cur.get<std::uint32_t>("header_crc32") != header_crc)
      cur.fail("the recording's header (origin, ids, format, labels) fails its CRC-32");
    const auto payload = cur.get<std::uint64_t>("payload length");
    s.payload_offset = cur.pos();
    cur.take(payload, "payload");
    // Deflate expands at most 1032-fold: a smaller payload cannot hold the samples, and checking
    // here keeps a damaged header from making read() allocate gigabytes for nothing.
    if (const std::uint64_t planes = 4 * e.n_samples * e.n_channels; planes / 1032 > payload)
      cur.fail(fmt::format("{} payload bytes cannot hold {} samples x {} channels", payload, e.n_samples, e.n_channels));
    s.payload_bytes = static_cast<std::size_t>(payload);
    impl_->entries.push_back(e);
    impl_->stored.push_back(std::move(s));
  }
  if (cur.remaining() != 0)
    throw Error(Exit::data, "{}: {} bytes follow the last of its {} recordings; the bundle is damaged or not a "
                "version {} bundle", p, cur.remaining(), n, bundle_version);
}

BundleReader::~BundleReader() = default;
BundleReader::BundleReader(BundleReader&&) noexcept = default;
BundleReader& BundleReader::operator=(BundleReader&&) noexcept = default;

const std::string& BundleReader::path() const noexcept { return impl_->path; }
const std::vector<BundleEntry>& BundleReader::entries() const noexcept { return impl_->entries; }

Recording BundleReader::read(std::size_t i) const {
  if (i >= impl_->stored.size())
    throw Error(Exit::software, "{}: recording {} asked, the bundle has {}", impl_->path, i, impl_->stored.size());
  const Stored& s = impl_->stored[i];
  const BundleEntry& e = s.entry;
  const std::size_t n = static_cast<std::size_t>(e.n_samples);
  const std::size_t total = n * e.n_channels;
  std::vector<unsigned char> planes(4 * total);
  uLongf len = static_cast<uLongf>(planes.size());
  const int zrc = uncompress(planes.data(), &len, reinterpret_cast<const Bytef*>(impl_->bytes.data() + s.payload_offset),
                             static_cast<uLong>(s.payload_bytes));
  if (zrc != Z_OK || len != planes.size())
    throw Error(Exit::data, "{}: recording {} ({}): the compressed samples are damaged ({}); restore the bundle",
                impl_->path, i, e.origin, zrc != Z_OK ? zError(zrc) : "wrong decompressed size");
  Recording r;
  r.origin = impl_->path + "#" + e.origin;
  r.session_id = e.session_id;
  r.recording_id = e.recording_id;
  r.n_channels = e.n_channels;
  r.sample_rate_hz = e.sample_rate_hz;
  r.samples.resize(total);
  for (std::uint32_t c = 0; c < e.n_channels; ++c) {
    std::uint32_t prev = 0;  // int32 bits (encoding 1) or float32 bits (encoding 2)
    for (std::size_t smp = 0; smp < n; ++smp) {
      const std::size_t k = c * n + smp;
      const std::uint32_t res = static_cast<std::uint32_t>(planes[k]) | static_cast<std::uint32_t>(planes[total + k]) << 8 |
                                static_cast<std::uint32_t>(planes[2 * total + k]) << 16 |
                                static_cast<std::uint32_t>(planes[3 * total + k]) << 24;
      float v = 0;
      if (e.encoding == encoding_int) {
        prev += static_cast<std::uint32_t>(unzigzag(res));  // modulo 2^32, as the encoder's difference
        v = static_cast<float>(static_cast<std::int32_t>(prev));
      } else {
        prev ^= res;
        v = std::bit_cast<float>(prev);
      }
      r.samples[smp * e.n_channels + c] = v;
    }
  }
  if (samples_crc(r.samples) != e.samples_crc32)
    throw Error(Exit::data, "{}: recording {} ({}): the decoded samples fail their CRC-32; restore the bundle",
                impl_->path, i, e.origin);
  r.labels.reserve(n);
  for (const auto& [label, count] : s.runs) r.labels.insert(r.labels.end(), count, label);
  return r;
}

std::vector<Recording> read_bundle(const std::string& path) {
  const BundleReader reader(path);
  std::vector<Recording> out;
  out.reserve(reader.entries().size());
  for (std::size_t i = 0; i < reader.entries().size(); ++i) out.push_back(reader.read(i));
  return out;
}

std::string default_bundle_path() {
  if (const char* env = std::getenv("MYOFLOW_BUNDLED"); env != nullptr && *env != '\0') return env;
  return MYOFLOW_BUNDLED_DEFAULT;
}

std::unique_ptr<Source> open_bundled(const std::string& path, const BundleSelection& sel) {
  detail::require_file(path, "bundle file",
                       "the repository ships data/bundled/3dc-participant1.myob; give bundled:<path> or set "
                       "MYOFLOW_BUNDLED");
  auto reader = std::make_shared<BundleReader>(path);
  const auto& entries = reader->entries();
  if (sel.splits)
    for (const auto& s : *sel.splits)
      if (s != "train" && s != "test") throw Error(Exit::usage, "bundled: split '{}' is neither train nor test", s);

  // Rank of a value in a list if the list is set, else of its first appearance in the bundle.
  auto rank = [](const auto& list, std::uint32_t v, const std::vector<std::uint32_t>& seen) -> std::size_t {
    const auto& l = list ? *list : seen;
    return static_cast<std::size_t>(std::find(l.begin(), l.end(), v) - l.begin());
  };
  std::vector<std::uint32_t> seen_sessions, seen_cycles, seen_gestures;
  for (const auto& e : entries) {
    for (auto [vec, v] : {std::pair{&seen_sessions, e.session_id}, std::pair{&seen_cycles, e.recording_id % 1000 / 100},
                          std::pair{&seen_gestures, e.recording_id % 100}})
      if (std::find(vec->begin(), vec->end(), v) == vec->end()) vec->push_back(v);
  }
  std::optional<std::vector<std::uint32_t>> split_ids;
  if (sel.splits) {
    split_ids.emplace();
    for (const auto& s : *sel.splits) split_ids->push_back(s == "train" ? 0u : 1u);
  }
  struct Item {
    std::size_t index;
    std::array<std::size_t, 3> key;
    std::uint32_t session_id, cycle;
  };
  std::vector<Item> items;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const std::uint32_t cycle = e.recording_id % 1000 / 100, gesture = e.recording_id % 100;
    const std::array<std::size_t, 3> key = {rank(split_ids, e.session_id, seen_sessions),
                                            rank(sel.cycles, cycle, seen_cycles),
                                            rank(sel.gestures, gesture, seen_gestures)};
    if ((split_ids && key[0] == split_ids->size()) || (sel.cycles && key[1] == sel.cycles->size()) ||
        (sel.gestures && key[2] == sel.gestures->size()))
      continue;
    items.push_back({i, key, e.session_id, cycle});
  }
  if (items.empty())
    throw Error(Exit::usage, "bundled: the selection (split=, cycles=, gestures=) matches none of the {} recordings "
                "of {}", entries.size(), path);
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.key < b.key; });
  detail::apply_order(
      items, sel.order, sel.seed, [](const Item& i) { return std::pair{i.session_id, i.cycle}; },
      [](const Item& i) { return i.session_id; });

  SourceInfo info;
  info.n_channels = entries[items.front().index].n_channels;
  info.sample_rate_hz = entries[items.front().index].sample_rate_hz;
  info.description = fmt::format("bundled {} ({} of its {} recordings), {} order", path, items.size(), entries.size(),
                                 nick(sel.order));
  std::vector<detail::ListSource::Loader> loaders;
  for (const auto& it : items) {
    const auto& e = entries[it.index];
    if (e.n_channels != info.n_channels || e.sample_rate_hz != info.sample_rate_hz)
      throw Error(Exit::data, "{}: recording {} ({}) has {} channels at {} Hz, the first selected {} at {} Hz; select "
                  "recordings of one format", path, it.index, e.origin, e.n_channels, e.sample_rate_hz, info.n_channels,
                  info.sample_rate_hz);
    loaders.emplace_back([reader, i = it.index] { return reader->read(i); });
  }
  return std::make_unique<detail::ListSource>(std::move(info), std::move(loaders));
}

}  // namespace myoflow::ingest
