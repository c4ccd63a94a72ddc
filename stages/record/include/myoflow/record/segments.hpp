#pragma once
// Where a recording's segments are: <dir>/<name>-<segment:06>.myorec, numbered from 0 in the
// order they were written. A recording named by a folder is every segment in it, by number
// (segments of several names in one folder: give the name, or one file).

#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::record {

inline constexpr const char* segment_extension = ".myorec";

struct SegmentFile {
  std::string path;
  std::string name;          // the prefix before -<segment>
  std::uint32_t segment = 0;
};

/// "<dir>/<name>-<segment:06>.myorec".
std::string segment_path(const std::string& dir, const std::string& name, std::uint32_t segment);
/// Throws Error(Exit::usage) unless name is 1..64 characters of [A-Za-z0-9_.-].
void check_segment_name(const std::string& name);
/// The segments in dir (of `name`, or of any name if empty), by name then number; none if dir is missing.
std::vector<SegmentFile> list_segments(const std::string& dir, const std::string& name = "");
/// A file (itself) or a folder (its segments). Throws Error(Exit::data) if there is no such
/// file or folder, the folder holds no segment, or it holds segments of more than one name.
std::vector<std::string> resolve_segments(const std::string& file_or_dir);

}  // namespace myoflow::record
