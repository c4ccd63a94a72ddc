// Model files: byte layout in model_file.hpp and docs/model-files.md.

#include "myoflow/model/model_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <system_error>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "myoflow/runtime/crc32.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

namespace {

constexpr std::size_t header_bytes = 8 + 4 + 8;            // magic, version, total_bytes
constexpr std::size_t min_file_bytes = header_bytes + 4 + 4 + 4;  // + n_meta, n_tensors, crc32
constexpr std::size_t max_name_bytes = 256;                // metadata keys and tensor names
constexpr std::uint64_t max_load_bytes = std::uint64_t{1} << 30;

// The keys ModelMeta stores in its own fields (class.<i> and feature.<key> are prefixes).
constexpr std::string_view known_keys[] = {"architecture", "classes", "feature_set", "filter", "window_ms",
                                           "hop_ms", "n_channels", "sample_rate_hz", "training_data",
                                           "created_utc", "model_version"};

bool is_known_key(std::string_view key) {
  return std::find(std::begin(known_keys), std::end(known_keys), key) != std::end(known_keys) ||
         key.starts_with("class.") || key.starts_with("feature.");
}

std::uint32_t crc32_of(const std::uint8_t* data, std::size_t n) { return runtime::crc32_ieee(0, data, n); }

template <class... Args>
[[noreturn]] void fail(std::string_view origin, fmt::format_string<Args...> f, Args&&... args) {
  throw Error(Exit::data, "{}: {}", origin, fmt::format(f, std::forward<Args>(args)...));
}

// What serialize() refuses, phrased for a writer.
template <class... Args>
[[noreturn]] void refuse(fmt::format_string<Args...> f, Args&&... args) {
  throw Error(Exit::data, "cannot write model file: {}", fmt::format(f, std::forward<Args>(args)...));
}

std::uint64_t saturating_product(const std::vector<std::uint32_t>& shape) noexcept {
  std::uint64_t p = 1;
  for (const std::uint32_t d : shape) {
    if (d == 0) return 0;
    if (p > std::numeric_limits<std::uint64_t>::max() / d) return std::numeric_limits<std::uint64_t>::max();
    p *= d;
  }
  return p;
}

std::string shape_text(const std::vector<std::uint32_t>& shape) { return fmt::format("[{}]", fmt::join(shape, ", ")); }

// ---- writing -------------------------------------------------------------------------------

class Writer {
 public:
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void text(std::string_view s) {
    if (s.size() > std::numeric_limits<std::uint32_t>::max()) refuse("a string of {} bytes is too long", s.size());
    u32(static_cast<std::uint32_t>(s.size()));
    out_.insert(out_.end(), s.begin(), s.end());
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void patch_u64(std::size_t at, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out_[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::vector<std::uint8_t>& bytes() { return out_; }

 private:
  std::vector<std::uint8_t> out_;
};

std::string number_text(double v) { return fmt::format("{}", v); }  // shortest round-trip form

std::vector<std::pair<std::string, std::string>> meta_pairs(const ModelMeta& m) {
  if (m.architecture.empty()) refuse("the architecture is empty");
  if (m.class_names.empty()) refuse("the model has no classes");
  for (const auto& [name, value] : {std::pair<const char*, double>{"window_ms", m.window_ms},
                                    {"hop_ms", m.hop_ms}, {"sample_rate_hz", m.sample_rate_hz}})
    if (!std::isfinite(value) || value < 0) refuse("{} is {}; it must be finite and >= 0", name, value);
  std::vector<std::pair<std::string, std::string>> kv;
  // Reserved up front: besides saving reallocations, this keeps GCC 12's -Wnull-dereference
  // from a false positive in vector's relocation code at -O3.
  kv.reserve(std::size(known_keys) + m.class_names.size() + m.feature_params.size() + m.extra.size());
  kv.emplace_back("architecture", m.architecture);
  kv.emplace_back("classes", fmt::format("{}", m.class_names.size()));
  for (std::size_t i = 0; i < m.class_names.size(); ++i) {
    if (m.class_names[i].empty()) refuse("class {} has an empty name", i);
    kv.emplace_back(fmt::format("class.{}", i), m.class_names[i]);
  }
  kv.emplace_back("feature_set", m.feature_set);
  for (const auto& [k, v] : m.feature_params) {
    if (k.empty()) refuse("a parameter of feature set '{}' has an empty name", m.feature_set);
    kv.emplace_back("feature." + k, v);
  }
  kv.emplace_back("filter", m.filter_mode);
  kv.emplace_back("window_ms", number_text(m.window_ms));
  kv.emplace_back("hop_ms", number_text(m.hop_ms));
  kv.emplace_back("n_channels", fmt::format("{}", m.n_channels));
  kv.emplace_back("sample_rate_hz", number_text(m.sample_rate_hz));
  kv.emplace_back("training_data", m.training_data);
  kv.emplace_back("created_utc", m.created_utc);
  kv.emplace_back("model_version", fmt::format("{}", m.model_version));
  for (const auto& [k, v] : m.extra) {
    if (k.empty()) refuse("an extra metadata key is empty");
    if (is_known_key(k)) refuse("the extra metadata key '{}' clashes with a key the format defines", k);
    kv.emplace_back(k, v);
  }
  std::set<std::string_view> seen;
  for (const auto& [k, v] : kv) {
    if (k.size() > max_name_bytes) refuse("the metadata key '{}...' is longer than {} bytes", k.substr(0, 32), max_name_bytes);
    if (!seen.insert(k).second) refuse("the metadata key '{}' appears twice", k);
  }
  return kv;
}

// ---- reading -------------------------------------------------------------------------------

// Reads little-endian fields from [pos, end); every read is checked against end first.
class Reader {
 public:
  Reader(std::span<const std::uint8_t> bytes, std::size_t pos, std::size_t end, std::string_view origin)
      : bytes_(bytes), pos_(pos), end_(end), origin_(origin) {}

  std::uint32_t u32(std::string_view what) {
    need(4, what);
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v |= std::uint32_t{bytes_[pos_ + i]} << (8 * i);
    pos_ += 4;
    return v;
  }
  std::uint64_t u64(std::string_view what) {
    need(8, what);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < 8; ++i) v |= std::uint64_t{bytes_[pos_ + i]} << (8 * i);
    pos_ += 8;
    return v;
  }
  std::string text(std::string_view what, std::size_t max_bytes) {
    const std::uint32_t n = u32(what);
    if (n > max_bytes) malformed("{} at byte {} claims {} bytes, at most {} are allowed", what, pos_ - 4, n, max_bytes);
    need(n, what);
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  void f32s(std::size_t n, std::vector<float>& out, std::string_view what) {
    // n was checked against left() by the caller.
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t v = 0;
      for (std::size_t b = 0; b < 4; ++b) v |= std::uint32_t{bytes_[pos_ + 4 * i + b]} << (8 * b);
      out[i] = std::bit_cast<float>(v);
      if (!std::isfinite(out[i])) malformed("{} holds {} at flat index {}; a model must be finite", what, out[i], i);
    }
    pos_ += 4 * n;
  }
  std::size_t left() const noexcept { return end_ - pos_; }
  std::size_t pos() const noexcept { return pos_; }

  template <class... Args>
  [[noreturn]] void malformed(fmt::format_string<Args...> f, Args&&... args) const {
    fail(origin_, "malformed model file (its checksum is right, so it was written wrongly): {}; re-export the model",
         fmt::format(f, std::forward<Args>(args)...));
  }

 private:
  void need(std::size_t n, std::string_view what) const {
    if (n > left())
      malformed("{} at byte {} needs {} bytes, only {} are left before the checksum", what, pos_, n, left());
  }

  std::span<const std::uint8_t> bytes_;
  std::size_t pos_, end_;
  std::string_view origin_;
};

template <class T>
T parse_number(const Reader& r, std::string_view key, const std::string& text) {
  T v{};
  const char* first = text.data();
  const char* last = first + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc{} || ptr != last || text.empty()) r.malformed("metadata {} = '{}' is not a number of its type", key, text);
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(v) || v < 0) r.malformed("metadata {} = '{}' must be finite and >= 0", key, text);
  }
  return v;
}

ModelMeta meta_from_pairs(const Reader& r, const std::vector<std::pair<std::string, std::string>>& kv) {
  std::map<std::string_view, const std::string*> index;
  for (const auto& [k, v] : kv)
    if (!index.emplace(k, &v).second) r.malformed("the metadata key '{}' appears twice", k);
  auto get = [&](const std::string& key) -> const std::string& {
    const auto it = index.find(key);
    if (it == index.end()) r.malformed("the metadata key '{}' is missing", key);
    return *it->second;
  };
  ModelMeta m;
  m.architecture = get("architecture");
  if (m.architecture.empty()) r.malformed("the architecture is empty");
  const auto n_classes = parse_number<std::uint64_t>(r, "classes", get("classes"));
  // Each class name is a metadata entry of its own, so kv.size() bounds a sane count.
  if (n_classes == 0 || n_classes > kv.size()) r.malformed("metadata classes = {} with {} metadata entries", n_classes, kv.size());
  m.class_names.reserve(static_cast<std::size_t>(n_classes));
  for (std::uint64_t i = 0; i < n_classes; ++i) {
    m.class_names.push_back(get(fmt::format("class.{}", i)));
    if (m.class_names.back().empty()) r.malformed("class {} has an empty name", i);
  }
  m.feature_set = get("feature_set");
  m.filter_mode = get("filter");
  m.window_ms = parse_number<double>(r, "window_ms", get("window_ms"));
  m.hop_ms = parse_number<double>(r, "hop_ms", get("hop_ms"));
  m.n_channels = parse_number<std::uint32_t>(r, "n_channels", get("n_channels"));
  m.sample_rate_hz = parse_number<double>(r, "sample_rate_hz", get("sample_rate_hz"));
  m.training_data = get("training_data");
  m.created_utc = get("created_utc");
  m.model_version = parse_number<std::uint64_t>(r, "model_version", get("model_version"));
  for (const auto& [k, v] : kv) {
    if (k.starts_with("class.")) {
      // Every class.<i> must be one of the names read above: no stray or malformed indices.
      std::uint64_t i = 0;
      const std::string_view idx = std::string_view(k).substr(6);
      const auto [ptr, ec] = std::from_chars(idx.data(), idx.data() + idx.size(), i);
      if (ec != std::errc{} || ptr != idx.data() + idx.size() || i >= n_classes || fmt::format("class.{}", i) != k)
        r.malformed("metadata key '{}' does not name one of the {} classes", k, n_classes);
    } else if (k.starts_with("feature.")) {
      if (k.size() == 8) r.malformed("a metadata key 'feature.' has no parameter name");
      m.feature_params.emplace_back(k.substr(8), v);
    } else if (!is_known_key(k)) {
      m.extra.emplace_back(k, v);
    }
  }
  return m;
}

}  // namespace

std::uint64_t NamedTensor::shape_size() const noexcept { return saturating_product(shape); }

const std::string* ModelMeta::find_extra(std::string_view key) const noexcept {
  for (const auto& [k, v] : extra)
    if (k == key) return &v;
  return nullptr;
}

const NamedTensor* ModelFile::find(std::string_view name) const noexcept {
  for (const auto& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

const NamedTensor& ModelFile::tensor(std::string_view name, const std::vector<std::uint32_t>& shape) const {
  const NamedTensor* t = find(name);
  const std::string_view where = origin.empty() ? std::string_view("model") : std::string_view(origin);
  if (t == nullptr)
    fail(where, "the {} model has no tensor '{}' (expected shape {}); is it a model of another architecture?",
         meta.architecture, name, shape_text(shape));
  if (t->shape != shape)
    fail(where, "tensor '{}' has shape {}, expected {} for this {} model ({} classes); the file does not fit its metadata, re-export the model",
         name, shape_text(t->shape), shape_text(shape), meta.architecture, meta.n_classes());
  return *t;
}

std::uint64_t ModelFile::parameter_count() const noexcept {
  std::uint64_t n = 0;
  for (const auto& t : tensors) n += t.values.size();
  return n;
}

std::vector<std::uint8_t> serialize(const ModelFile& model) {
  const auto kv = meta_pairs(model.meta);
  std::set<std::string_view> names;
  for (const auto& t : model.tensors) {
    if (t.name.empty() || t.name.size() > max_name_bytes) refuse("a tensor name must have 1..{} bytes", max_name_bytes);
    if (!names.insert(t.name).second) refuse("the tensor name '{}' appears twice", t.name);
    if (t.shape.size() > max_tensor_rank) refuse("tensor '{}' has rank {}, at most {} is allowed", t.name, t.shape.size(), max_tensor_rank);
    if (t.shape_size() != t.values.size())
      refuse("tensor '{}' has shape {} ({} values) but holds {} values", t.name, shape_text(t.shape), t.shape_size(), t.values.size());
    for (std::size_t i = 0; i < t.values.size(); ++i)
      if (!std::isfinite(t.values[i])) refuse("tensor '{}' holds {} at flat index {}; a model must be finite", t.name, t.values[i], i);
  }
  if (kv.size() > std::numeric_limits<std::uint32_t>::max() || model.tensors.size() > std::numeric_limits<std::uint32_t>::max())
    refuse("too many entries");

  Writer w;
  w.bytes().insert(w.bytes().end(), model_file_magic.begin(), model_file_magic.end());
  w.u32(model_file_version);
  w.u64(0);  // total_bytes, patched below
  w.u32(static_cast<std::uint32_t>(kv.size()));
  for (const auto& [k, v] : kv) {
    w.text(k);
    w.text(v);
  }
  w.u32(static_cast<std::uint32_t>(model.tensors.size()));
  for (const auto& t : model.tensors) {
    w.text(t.name);
    w.u32(static_cast<std::uint32_t>(t.shape.size()));
    for (const std::uint32_t d : t.shape) w.u32(d);
    for (const float v : t.values) w.f32(v);
  }
  const std::size_t total = w.bytes().size() + 4;
  w.patch_u64(12, total);
  w.u32(crc32_of(w.bytes().data(), w.bytes().size()));
  return std::move(w.bytes());
}

ModelFile parse(std::span<const std::uint8_t> bytes, std::string_view origin) {
  const std::size_t n = bytes.size();
  if (n == 0) fail(origin, "empty model file (0 bytes); copy or export it again");
  const std::size_t magic_n = std::min(n, model_file_magic.size());
  if (std::memcmp(bytes.data(), model_file_magic.data(), magic_n) != 0) {
    std::string start;
    for (std::size_t i = 0; i < magic_n; ++i) {
      const auto c = static_cast<char>(bytes[i]);
      start += (c >= 0x20 && c < 0x7f) ? std::string(1, c) : fmt::format("\\x{:02x}", bytes[i]);
    }
    fail(origin, "not a myoflow model file: it starts with \"{}\", a model file with \"{}\"; give a file written by myoflow (save, train or import)",
         start, model_file_magic);
  }
  if (n < min_file_bytes)
    fail(origin, "truncated model file: {} bytes, a model file has at least {}; copy or export it again", n, min_file_bytes);
  Reader head(bytes, model_file_magic.size(), header_bytes, origin);
  const std::uint32_t version = head.u32("format_version");
  if (version != model_file_version)
    fail(origin, "model file format version {}, this myoflow reads version {}; use a myoflow that reads version {}, or re-export the model with this one",
         version, model_file_version, version);
  const std::uint64_t total = head.u64("total_bytes");
  if (total != n) {
    if (n < total) fail(origin, "truncated model file: {} bytes, its header says {}; copy or export it again", n, total);
    fail(origin, "model file has {} bytes after its end (its header says {} bytes, the data is {}); copy or export it again", n - total, total, n);
  }
  const std::size_t body_end = n - 4;
  Reader crc_reader(bytes, body_end, n, origin);
  const std::uint32_t stored = crc_reader.u32("crc32");
  const std::uint32_t computed = crc32_of(bytes.data(), body_end);
  if (stored != computed)
    fail(origin, "model file checksum mismatch (stored 0x{:08x}, computed 0x{:08x} over {} bytes): the file is corrupt; copy or export it again",
         stored, computed, body_end);

  Reader r(bytes, header_bytes, body_end, origin);
  const std::uint32_t n_meta = r.u32("n_meta");
  if (n_meta > r.left() / 8) r.malformed("n_meta = {} entries cannot fit in the {} bytes left", n_meta, r.left());
  std::vector<std::pair<std::string, std::string>> kv;
  kv.reserve(n_meta);
  for (std::uint32_t i = 0; i < n_meta; ++i) {
    std::string key = r.text(fmt::format("metadata key {}", i), max_name_bytes);
    std::string value = r.text(fmt::format("metadata value '{}'", key), std::numeric_limits<std::uint32_t>::max());
    kv.emplace_back(std::move(key), std::move(value));
  }
  ModelFile model;
  model.origin = std::string(origin);
  model.meta = meta_from_pairs(r, kv);

  const std::uint32_t n_tensors = r.u32("n_tensors");
  if (n_tensors > r.left() / 9) r.malformed("n_tensors = {} tensors cannot fit in the {} bytes left", n_tensors, r.left());
  std::set<std::string> names;
  model.tensors.reserve(n_tensors);
  for (std::uint32_t i = 0; i < n_tensors; ++i) {
    NamedTensor t;
    t.name = r.text(fmt::format("the name of tensor {}", i), max_name_bytes);
    if (t.name.empty()) r.malformed("tensor {} has an empty name", i);
    if (!names.insert(t.name).second) r.malformed("the tensor name '{}' appears twice", t.name);
    const std::uint32_t rank = r.u32(fmt::format("the rank of tensor '{}'", t.name));
    if (rank > max_tensor_rank) r.malformed("tensor '{}' has rank {}, at most {} is allowed", t.name, rank, max_tensor_rank);
    for (std::uint32_t d = 0; d < rank; ++d) t.shape.push_back(r.u32(fmt::format("dimension {} of tensor '{}'", d, t.name)));
    const std::uint64_t count = t.shape_size();
    if (count > r.left() / 4)
      r.malformed("tensor '{}' of shape {} needs {} values, only {} bytes are left", t.name, shape_text(t.shape), count, r.left());
    r.f32s(static_cast<std::size_t>(count), t.values, fmt::format("tensor '{}'", t.name));
    model.tensors.push_back(std::move(t));
  }
  if (r.left() != 0) r.malformed("{} bytes follow the last tensor", r.left());
  return model;
}

void save(const ModelFile& model, const std::filesystem::path& path) {
  const auto bytes = serialize(model);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(Exit::data, "{}: cannot create the model file: {}", tmp.string(), std::strerror(errno));
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw Error(Exit::data, "{}: writing {} bytes failed (disk full?)", tmp.string(), bytes.size());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error(Exit::data, "{}: cannot rename {} to it: {}", path.string(), tmp.string(), ec.message());
  }
}

namespace {

// Who may have written this entry, if not root or us; "" if nobody else.
std::string foreign_writer(const std::filesystem::path& p, bool folder) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return fmt::format("cannot stat it: {}", std::strerror(errno));
  if (st.st_uid != 0 && st.st_uid != geteuid()) return fmt::format("it belongs to user {}", st.st_uid);
  if (folder && (st.st_mode & S_ISVTX) != 0) return "";  // sticky: others cannot replace our entries
  if ((st.st_mode & S_IWOTH) != 0) return "everyone may write it";
  if ((st.st_mode & S_IWGRP) != 0 && st.st_gid != 0 && st.st_gid != getegid())
    return fmt::format("group {} may write it", st.st_gid);
  return "";
}

void check_chain(const std::filesystem::path& file, const std::string& origin) {
  if (const auto why = foreign_writer(file, false); !why.empty())
    throw Error(Exit::data, "{}: refusing an untrusted model file ({}); keep models where only you (or root) can write, "
                "or allow it explicitly (allow_untrusted_model=true, MYOFLOW_ALLOW_UNTRUSTED_MODELS=1)", origin, why);
  for (auto dir = file.parent_path(); !dir.empty(); dir = dir.parent_path()) {
    if (const auto why = foreign_writer(dir, true); !why.empty())
      throw Error(Exit::data, "{}: refusing an untrusted model file: its folder {} is not safe ({}); keep models where "
                  "only you (or root) can write, or allow it explicitly (allow_untrusted_model=true, "
                  "MYOFLOW_ALLOW_UNTRUSTED_MODELS=1)", origin, dir.string(), why);
    if (dir == dir.parent_path()) break;
  }
}

}  // namespace

void require_trusted(const std::filesystem::path& path) {
  const std::string origin = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return;  // reading it says what is missing
  const auto given = std::filesystem::absolute(path, ec).lexically_normal();
  if (ec) throw Error(Exit::data, "{}: cannot read the model file: {}", origin, ec.message());
  check_chain(given, origin);
  const auto resolved = std::filesystem::canonical(path, ec);  // a symlink's target, and its folders
  if (ec) throw Error(Exit::data, "{}: cannot read the model file: {}", origin, ec.message());
  if (resolved != given) check_chain(resolved, origin);
}

ModelFile load(const std::filesystem::path& path, Trust trust) {
  const std::string origin = path.string();
  const char* allow = std::getenv("MYOFLOW_ALLOW_UNTRUSTED_MODELS");
  if (trust == Trust::checked && !(allow != nullptr && std::string_view(allow) == "1")) require_trusted(path);
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(Exit::data, "{}: cannot read the model file: {}", origin, ec.message());
  if (size > max_load_bytes)
    throw Error(Exit::data, "{}: {} bytes is not a model file (more than {}); check the path", origin, size, max_load_bytes);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(Exit::data, "{}: cannot open the model file: {}", origin, std::strerror(errno));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (in.gcount() != static_cast<std::streamsize>(bytes.size()))
    throw Error(Exit::data, "{}: read {} of its {} bytes; is it being written?", origin, in.gcount(), bytes.size());
  return parse(bytes, origin);
}

}  // namespace myoflow::model
