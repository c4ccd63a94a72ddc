#include "list_source.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "myoflow/runtime/error.hpp"

namespace myoflow::ingest::detail {

ListSource::ListSource(SourceInfo info, std::vector<Loader> loaders)
    : info_(std::move(info)), loaders_(std::move(loaders)) {
  info_.n_recordings = loaders_.size();
}

std::optional<Recording> ListSource::next() {
  if (next_ >= loaders_.size()) return std::nullopt;
  // Advance first: a recording that throws is not retried forever.
  Recording r = loaders_[next_++]();
  if (r.n_channels != info_.n_channels || r.sample_rate_hz != info_.sample_rate_hz)
    throw Error(Exit::data, "{}: has {} channels at {} Hz, but this source ({}) is {} channels at {} Hz; "
                "give every recording of a session the same channel count and rate",
                r.origin, r.n_channels, r.sample_rate_hz, info_.description, info_.n_channels, info_.sample_rate_hz);
  return r;
}

std::string read_file(const std::string& path, std::string_view what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(Exit::data, "{}: is a folder, not a {}; give the file's path", path, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(Exit::data, "{}: cannot open the {} (missing or unreadable); check the path", path, what);
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw Error(Exit::data, "{}: read error in the {}", path, what);
  return std::move(s).str();
}

void require_file(const std::string& path, std::string_view what, std::string_view hint) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(Exit::data, "{}: no such {}{}; {}", path, what,
                std::filesystem::exists(path, ec) ? " (it exists but is not a regular file)" : "", hint);
}

void require_folder(const std::string& path, std::string_view what, std::string_view hint) {
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec))
    throw Error(Exit::data, "{}: no such {}{}; {}", path, what,
                std::filesystem::exists(path, ec) ? " (it exists but is not a folder)" : "", hint);
}

}  // namespace myoflow::ingest::detail
