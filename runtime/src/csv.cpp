#include "myoflow/runtime/csv.hpp"

#include <sstream>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"

namespace myoflow::runtime {

std::vector<std::string> csv_fields(std::string_view line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"' && quoted && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

std::size_t CsvTable::column(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  std::string known;
  for (const auto& c : columns) known += (known.empty() ? "" : ", ") + c;
  throw Error(Exit::data, "{} has no column '{}'; its columns: {}", path, name, known);
}

CsvTable read_csv(const std::string& path, std::string_view header_start) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::exception& e) {
    throw Error(Exit::data, "cannot read {}: {}", path, e.what());
  }
  CsvTable t;
  t.path = path;
  std::istringstream in(text);
  std::string line;
  bool header = false;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') t.comments.push_back(line);
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line.rfind(header_start, 0) != 0) continue;
      t.columns = csv_fields(line);
      header = true;
      continue;
    }
    auto f = csv_fields(line);
    if (f.size() != t.columns.size())
      throw Error(Exit::data, "{}:{}: {} fields where the header has {}", path, n, f.size(), t.columns.size());
    t.rows.push_back(std::move(f));
    t.lines.push_back(n);
  }
  if (!header) throw Error(Exit::data, "{} has no header line{}", path, header_start.empty() ? "" : fmt::format(" (starting '{}')", header_start));
  return t;
}

}  // namespace myoflow::runtime
