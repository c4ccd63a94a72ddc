#pragma once
// Shared by the record tests: a scratch folder, deterministic messages, a whole file's bytes.

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "myoflow/record/writer.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::test {

struct ScratchDir {
  std::string path;
  explicit ScratchDir(const std::string& name) {
    path = (std::filesystem::temp_directory_path() / fmt::format("myoflow-record-{}-{}", name, getpid())).string();
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() { std::filesystem::remove_all(path); }
};

/// Block k of a stream: every field and every sample (used or not) depends on k.
inline msg::SampleBlock block(std::uint64_t k, std::uint32_t channels = 10, std::uint32_t samples = 10) {
  msg::SampleBlock b;
  std::memset(&b, 0, sizeof b);
  b.hdr.schema_version = msg::schema_version;
  b.hdr.stream_id = 1;
  b.hdr.seq = k;
  b.hdr.source_time_ns = static_cast<std::int64_t>(1'000'000 * k + 17);
  b.hdr.label = static_cast<std::int32_t>(k % 11);
  b.hdr.session_id = 3;
  b.hdr.recording_id = 3000 + static_cast<std::uint32_t>(k / 50);
  b.n_channels = channels;
  b.n_samples = samples;
  b.sample_rate_hz = 1000.0;
  b.first_sample_index = (k % 50) * samples;
  for (std::uint32_t c = 0; c < msg::max_channels; ++c)
    for (std::uint32_t s = 0; s < msg::max_block_samples; ++s)
      b.data[c][s] = static_cast<float>(k) * 0.5f + static_cast<float>(c) * 100.0f - static_cast<float>(s) * 0.001f;
  return b;
}

inline record::StreamSpec block_stream(const std::string& topic = "raw") {
  return {topic, "SampleBlock", sizeof(msg::SampleBlock), msg::schema_version};
}

inline std::vector<std::uint8_t> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(b.data()),
                                                                 static_cast<std::streamsize>(b.size()));
}

}  // namespace myoflow::test
