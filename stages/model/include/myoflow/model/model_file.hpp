#pragma once
// Model files: one self-describing, versioned, checksummed container for every model myoflow
// runs (Spectrogram ConvNet, TSD DNN, LDA). The same bytes are a file on disk and the payload
// of a ModelUpdate message (at most msg MAX_MODEL_BYTES = 1 MiB there), so parse() works from a
// buffer and load()/save() only add the file I/O. docs/model-files.md describes the format too.
//
// Format, version 1, every number little-endian, no padding:
//
//   offset  bytes  field
//   0       8      magic "MYOFLOWM"
//   8       4      u32 format_version = 1
//   12      8      u64 total_bytes: the whole file, this header and the trailing CRC included
//   20      4      u32 n_meta, then n_meta x { u32 key_bytes, key, u32 value_bytes, value }
//                  (UTF-8, keys unique; the keys ModelMeta knows are listed below)
//           4      u32 n_tensors, then n_tensors x
//                    { u32 name_bytes, name (UTF-8, unique), u32 rank (0..8), rank x u32 dim,
//                      dim_0 * ... * dim_{rank-1} x f32 values, C order (last dim fastest) }
//   total_bytes-4  u32 crc32: zlib's CRC-32 (as Python's zlib.crc32) of bytes [0, total_bytes - 4)
//
//   Metadata keys (all required; values are text, numbers in decimal, floating point as the
//   shortest text that reads back to the same double):
//     architecture   "lda", "spectrogram-convnet", "tsd-dnn", ...
//     classes        number of classes K; then class.0 .. class.<K-1>: the class names
//     feature_set    as in graph files: "htd", "tsd", ...; feature.<key>: the set's parameters
//     filter         the filter mode the features were computed after: "streaming", "reference", "none"
//     window_ms  hop_ms  n_channels  sample_rate_hz
//     training_data  identity of the training data, free text
//     created_utc    ISO 8601, e.g. "2025-01-31T12:00:00Z"
//     model_version  u64, monotonically increasing across the updates of one deployment
//   Any other key is kept, in order, in ModelMeta::extra.
//
// parse() checks, in this order: the magic, the format version, total_bytes against the buffer
// size, the CRC, then every length against the bytes left, the metadata and the tensors (names
// unique, values finite). Any failure throws Error(Exit::data) naming the origin, what is wrong
// and what to do; it never reads outside the buffer. serialize() refuses (Error) what parse()
// would refuse, so a written file always reads back. All functions are thread-safe (no shared
// state).

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace myoflow::model {

inline constexpr std::string_view model_file_magic = "MYOFLOWM";
inline constexpr std::uint32_t model_file_version = 1;
inline constexpr std::uint32_t max_tensor_rank = 8;

/// A float32 tensor, C order (row-major, last dimension fastest).
struct NamedTensor {
  std::string name;                  // e.g. "coef", "conv1.weight"
  std::vector<std::uint32_t> shape;  // outermost first; empty = a scalar (one value)
  std::vector<float> values;         // product(shape) values

  /// product(shape): the number of values the shape asks for (1 for a scalar).
  std::uint64_t shape_size() const noexcept;
};

/// What a model was made for and from. Typed here, key/value text in the file (see above).
struct ModelMeta {
  std::string architecture;
  std::vector<std::string> class_names;  // K = class_names.size(), index = class number
  std::string feature_set;
  std::vector<std::pair<std::string, std::string>> feature_params;  // e.g. {"ssc_threshold", "100"}
  std::string filter_mode = "streaming";
  double window_ms = 0.0;
  double hop_ms = 0.0;
  std::uint32_t n_channels = 0;
  double sample_rate_hz = 0.0;
  std::string training_data;
  std::string created_utc;  // runtime::utc_now_iso8601() when made
  std::uint64_t model_version = 0;
  std::vector<std::pair<std::string, std::string>> extra;  // other keys, unique, none of the above

  std::size_t n_classes() const noexcept { return class_names.size(); }
  /// The value of an extra key, or nullptr.
  const std::string* find_extra(std::string_view key) const noexcept;
};

struct ModelFile {
  ModelMeta meta;
  std::vector<NamedTensor> tensors;  // in file order, names unique
  std::string origin;                // where it was parsed from, for messages; not stored

  /// The tensor called name, or nullptr.
  const NamedTensor* find(std::string_view name) const noexcept;
  /// The tensor called name, which must have exactly this shape. Throws Error(Exit::data) naming
  /// the origin, the tensor, the shape found and the shape expected.
  const NamedTensor& tensor(std::string_view name, const std::vector<std::uint32_t>& shape) const;
  /// Sum of the tensors' value counts.
  std::uint64_t parameter_count() const noexcept;
};

/// The file's bytes. Throws Error(Exit::data) if the model could not be parsed back: duplicate
/// or empty names, a tensor whose values do not fill its shape, rank > 8, non-finite values, an
/// extra key that clashes with a known one, non-finite or negative window/hop/rate.
std::vector<std::uint8_t> serialize(const ModelFile& model);

/// Reads a model from bytes (a file's content or a ModelUpdate payload). origin names the bytes
/// in messages ("models/lda.myom", "ModelUpdate v7 from trainer"). Throws Error(Exit::data).
ModelFile parse(std::span<const std::uint8_t> bytes, std::string_view origin);

/// Writes serialize(model) to path.tmp, then renames it to path: readers never see half a file.
/// Throws Error(Exit::data) on I/O failure.
void save(const ModelFile& model, const std::filesystem::path& path);

/// Whether load() checks where a model file lives before it reads it.
enum class Trust {
  checked,  // refuse a file that someone other than root or this user could have written
  any,      // explicitly allowed (a stage's allow_untrusted_model=true, MYOFLOW_ALLOW_UNTRUSTED_MODELS=1)
};

/// Throws Error(Exit::data) unless the file and every folder above it (as given, and resolved)
/// belong to root or this user and are not writable by others, nor by a group other than root's
/// or this process's; a folder with the sticky bit (/tmp) is fine, since nobody can replace an
/// entry of ours there. A model decides what the classifier outputs: one that another user could
/// swap is refused, the way ssh refuses a key file others can write.
void require_trusted(const std::filesystem::path& path);

/// Reads and parses a model file; origin is the path. Checks it first (require_trusted) unless
/// trust is Trust::any or MYOFLOW_ALLOW_UNTRUSTED_MODELS=1. Throws Error(Exit::data).
ModelFile load(const std::filesystem::path& path, Trust trust = Trust::checked);

}  // namespace myoflow::model
