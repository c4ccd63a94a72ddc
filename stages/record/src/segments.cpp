// Segment file names (segments.hpp).

#include "myoflow/record/segments.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>

#include "myoflow/runtime/error.hpp"

namespace myoflow::record {

std::string segment_path(const std::string& dir, const std::string& name, std::uint32_t segment) {
  return fmt::format("{}/{}-{:06}{}", dir, name, segment, segment_extension);
}

void check_segment_name(const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-';
  });
  if (!ok) throw Error(Exit::usage, "recording name '{}' must be 1..64 characters of A-Z a-z 0-9 _ . -", name);
}

std::vector<SegmentFile> list_segments(const std::string& dir, const std::string& name) {
  std::vector<SegmentFile> out;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return out;
  const std::string ext = segment_extension;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    if (f.size() <= ext.size() + 7 || f.compare(f.size() - ext.size(), ext.size(), ext) != 0) continue;
    const std::string stem = f.substr(0, f.size() - ext.size());
    const auto dash = stem.rfind('-');
    if (dash == std::string::npos || dash == 0) continue;
    std::uint32_t n = 0;
    const char* first = stem.data() + dash + 1;
    const char* last = stem.data() + stem.size();
    const auto [end, rc] = std::from_chars(first, last, n);
    if (rc != std::errc{} || end != last || last - first < 6) continue;
    SegmentFile s{e.path().string(), stem.substr(0, dash), n};
    if (!name.empty() && s.name != name) continue;
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(), [](const SegmentFile& a, const SegmentFile& b) {
    return a.name != b.name ? a.name < b.name : a.segment < b.segment;
  });
  return out;
}

std::vector<std::string> resolve_segments(const std::string& file_or_dir) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(file_or_dir, ec)) return {file_or_dir};
  if (!std::filesystem::is_directory(file_or_dir, ec))
    throw Error(Exit::data, "recording {}: no such file or folder; give a .myorec segment or the folder of one recording",
                file_or_dir);
  const auto segs = list_segments(file_or_dir);
  if (segs.empty())
    throw Error(Exit::data, "recording folder {} holds no <name>-<NNNNNN>.myorec segment", file_or_dir);
  if (segs.front().name != segs.back().name)
    throw Error(Exit::data, "recording folder {} holds segments of more than one recording ('{}', '{}'); give one "
                "segment file, or keep one recording per folder", file_or_dir, segs.front().name, segs.back().name);
  std::vector<std::string> out;
  for (const auto& s : segs) out.push_back(s.path);
  return out;
}

}  // namespace myoflow::record
