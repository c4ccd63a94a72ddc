#pragma once
// Internal: the strict reader of delimited numeric text that every text format goes through.
// A table is rows of equally many numbers; anything else is an Error(Exit::data) naming the file,
// the line (1-based) and the column (0-based index), what was found, and `hint` (what to do).

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace myoflow::ingest::detail {

struct TextTableSpec {
  char delimiter = ',';      // ' ' splits on runs of blanks
  std::size_t columns = 0;   // 0: the first data line decides
  bool integers = false;     // every value an integer with |v| <= 2^24 (exact in float32)
  std::size_t skip_rows = 0; // header lines
  std::string_view hint;     // appended to every message, e.g. "fix or replace the file"
};

struct TextTable {
  std::size_t n_rows = 0;
  std::size_t n_columns = 0;
  std::size_t first_line = 1;  // line number of row 0
  std::vector<double> values;  // [row][column], row-major; every value finite and within float32
};

/// Lines: LF, with an optional CR before it; the last line may lack the LF; a UTF-8 BOM is
/// skipped; trailing blank lines are ignored, any other blank line is refused, as is an empty file.
TextTable read_text_table(const std::string& path, const TextTableSpec& spec);

/// "comma", "tab", ... for messages.
std::string_view delimiter_name(char delimiter) noexcept;

}  // namespace myoflow::ingest::detail
