#include "text_table.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>

#include "list_source.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::ingest::detail {
namespace {

constexpr std::int64_t max_exact_float_int = std::int64_t{1} << 24;

bool is_blank(char c) noexcept { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

bool blank_line(std::string_view s) noexcept { return trim(s).empty(); }

// Splits a line into fields (kept as views into the file text).
void split(std::string_view line, char delimiter, std::vector<std::string_view>& fields) {
  fields.clear();
  if (delimiter == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_blank(line[i])) ++i;
      const std::size_t b = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      if (i > b) fields.push_back(line.substr(b, i - b));
    }
    return;
  }
  std::size_t b = 0;
  while (true) {
    const auto e = line.find(delimiter, b);
    fields.push_back(trim(line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b)));
    if (e == std::string_view::npos) break;
    b = e + 1;
  }
}

struct Where {
  const std::string& path;
  std::size_t line;
  std::string_view hint;
};

[[noreturn]] void bad_value(const Where& w, std::size_t column, std::string_view text, std::string_view what) {
  throw Error(Exit::data, "{}:{}: column {} (0-based): '{}' {}; {}", w.path, w.line, column, text, what, w.hint);
}

double parse_value(std::string_view text, const Where& w, std::size_t column, bool integers) {
  if (text.empty()) bad_value(w, column, text, "is empty: a value is missing");
  std::string_view t = text;
  if (t.size() > 1 && t[0] == '+' && t[1] != '-') t.remove_prefix(1);
  if (integers) {
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec == std::errc{} && end == t.data() + t.size()) {
      if (v > max_exact_float_int || v < -max_exact_float_int)
        bad_value(w, column, text, "is beyond +-2^24 and cannot be stored exactly as float32");
      return static_cast<double>(v);
    }
    // Say why: a NaN, a decimal, or not a number at all.
    double d = 0;
    const auto [dend, dec] = std::from_chars(t.data(), t.data() + t.size(), d);
    if (dec == std::errc{} && dend == t.data() + t.size()) {
      if (!std::isfinite(d)) bad_value(w, column, text, "is NaN or infinite");
      bad_value(w, column, text, "is not an integer (this format holds integer ADC counts)");
    }
    if (ec == std::errc::result_out_of_range) bad_value(w, column, text, "is out of range");
    bad_value(w, column, text, "is not a number");
  }
  double v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc::result_out_of_range) bad_value(w, column, text, "is out of range");
  if (ec != std::errc{} || end != t.data() + t.size()) bad_value(w, column, text, "is not a number");
  if (!std::isfinite(v)) bad_value(w, column, text, "is NaN or infinite");
  if (!std::isfinite(static_cast<float>(v))) bad_value(w, column, text, "is beyond the float32 range");
  return v;
}

}  // namespace

std::string_view delimiter_name(char delimiter) noexcept {
  switch (delimiter) {
    case ',': return "comma";
    case ';': return "semicolon";
    case '\t': return "tab";
    case ' ': return "blank";
    default: return "delimiter";
  }
}

TextTable read_text_table(const std::string& path, const TextTableSpec& spec) {
  const std::string text = read_file(path, "text file");
  std::string_view rest(text);
  if (rest.starts_with("\xEF\xBB\xBF")) rest.remove_prefix(3);
  TextTable t;
  t.n_columns = spec.columns;
  t.first_line = spec.skip_rows + 1;
  t.values.reserve(text.size() / 4);
  std::vector<std::string_view> fields;
  std::size_t line_no = 0;
  std::size_t first_blank = 0;  // line number of a blank line not (yet) known to be trailing
  while (!rest.empty()) {
    const auto nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    const bool had_newline = nl != std::string_view::npos;
    rest = had_newline ? rest.substr(nl + 1) : std::string_view{};
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no <= spec.skip_rows) continue;
    if (blank_line(line)) {
      if (first_blank == 0) first_blank = line_no;
      continue;
    }
    if (first_blank != 0)
      throw Error(Exit::data, "{}:{}: the line is blank, but data follows on line {}; remove the blank line "
                  "(or check the file for a lost or merged part); {}", path, first_blank, line_no, spec.hint);
    split(line, spec.delimiter, fields);
    const Where w{path, line_no, spec.hint};
    if (t.n_columns == 0) t.n_columns = fields.size();
    if (fields.size() != t.n_columns) {
      const bool last = !had_newline || rest.find_first_not_of(" \t\r\n") == std::string_view::npos;
      throw Error(Exit::data, "{}:{}: expected {} {}-separated values, found {}{}; {}", path, line_no, t.n_columns,
                  delimiter_name(spec.delimiter), fields.size(),
                  last && fields.size() < t.n_columns ? " (the file looks truncated)" : "", spec.hint);
    }
    for (std::size_t c = 0; c < fields.size(); ++c) t.values.push_back(parse_value(fields[c], w, c, spec.integers));
    ++t.n_rows;
  }
  if (t.n_rows == 0)
    throw Error(Exit::data, "{}: no data: the file is empty{}; {}", path,
                spec.skip_rows > 0 ? fmt::format(" after the {} skipped line(s)", spec.skip_rows) : "", spec.hint);
  return t;
}

}  // namespace myoflow::ingest::detail
