#pragma once
// The one reader of the CSV files myoflow writes itself (bench results, trace records, stage
// counters, paper tables) and of Google Benchmark's: a header line naming the columns, then one
// row per line. Fields are separated by ','; a field may be "quoted" to hold commas, with "" for
// a quote inside. Lines that start with '#' are comments, '\r' line ends are accepted, blank
// lines are skipped. Outside data (recordings) has its own, stricter readers in stages/ingest.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace myoflow::runtime {

/// One line's fields.
std::vector<std::string> csv_fields(std::string_view line);

struct CsvTable {
  std::string path;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;  // each as long as columns
  std::vector<std::size_t> lines;              // the file's line number of each row, for messages
  std::vector<std::string> comments;           // the '#' lines, in order, as written

  /// The index of a column; Error(data) naming the file and its columns if there is none.
  std::size_t column(std::string_view name) const;
  /// Row r's field in the column called name.
  const std::string& at(std::size_t r, std::string_view name) const { return rows.at(r)[column(name)]; }
};

/// Reads path. The header is the first line that starts with header_start (lines before it are
/// skipped: Google Benchmark writes its context there). Throws Error(data) if the file cannot be
/// read, has no header, or has a row whose field count is not the header's ("path:line: ...").
CsvTable read_csv(const std::string& path, std::string_view header_start = "");

}  // namespace myoflow::runtime
