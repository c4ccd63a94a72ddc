#include "myoflow/eval/report.hpp"

#include "myoflow/plot/columns.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

#include <fmt/format.h>

#include "myoflow/eval/statistics.hpp"
#include "myoflow/runtime/csv.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::eval {

namespace {
std::string pct(double v) { return v < 0 ? "–" : fmt::format("{:.1f}", 100 * v); }
std::string header(const std::string& title, const std::vector<std::string>& columns) {
  std::string t = fmt::format("\n### {}\n\n| | {} |\n|---|", title, fmt::join(columns, " | "));
  for (std::size_t i = 0; i < columns.size(); ++i) t += "---|";
  return t + "\n";
}
std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
}  // namespace

double mean_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double std_of(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

const PaperRow* PaperTable::find(const std::string& group, const std::string& row) const {
  const auto it = rows.find({group, row});
  return it == rows.end() ? nullptr : &it->second;
}

PaperTable read_paper_table(const std::string& dir, const std::string& protocol) {
  PaperTable t;
  const std::string path = dir + "/" + protocol + ".csv";
  if (!std::filesystem::exists(path)) return t;
  const runtime::CsvTable csv = runtime::read_csv(path);
  if (!csv.comments.empty()) t.source = csv.comments.front().substr(csv.comments.front().find_first_not_of("# "));  // the table's source
  const std::vector<std::string> columns = {"group", "row", "mean", "std", "rank", "h0", "dz"};
  if (csv.columns != columns)
    throw Error(Exit::data, "{}: the header is not group,row,mean,std,rank,h0,dz", path);
  for (const auto& f : csv.rows) t.rows[{f[0], f[1]}] = PaperRow{f[2], f[3], f[4], f[5], f[6]};
  return t;
}

void Report::table(const std::string& title, const std::vector<std::string>& columns,
                   const std::vector<std::pair<std::string, std::vector<double>>>& rows) {
  std::string t = header(title, columns);
  for (const auto& [name, values] : rows) {
    std::vector<std::string> cells;
    for (std::size_t i = 0; i < values.size(); ++i) {
      cells.push_back(pct(values[i]));
      csv += fmt::format("{},{},{},{}\n", csv_cell(title), csv_cell(name), csv_cell(columns.at(i)), values[i]);
    }
    t += fmt::format("| {} | {} |\n", name, fmt::join(cells, " | "));
  }
  fmt::print("{}", t);
  std::fflush(stdout);
  markdown += t;
  figures.push_back({title, columns, rows});
}

void Report::text_table(const std::string& title, const std::vector<std::string>& columns,
                        const std::vector<std::pair<std::string, std::vector<std::string>>>& rows) {
  std::string t = header(title, columns);
  for (const auto& [name, cells] : rows) {
    t += fmt::format("| {} | {} |\n", name, fmt::join(cells, " | "));
    for (std::size_t i = 0; i < cells.size(); ++i)
      csv += fmt::format("{},{},{},{}\n", csv_cell(title), csv_cell(name), csv_cell(columns.at(i)), csv_cell(cells[i]));
  }
  fmt::print("{}", t);
  std::fflush(stdout);
  markdown += t;
}

void Report::comparison(const std::string& title, const std::vector<MethodScores>& methods, std::size_t baseline,
                        const PaperTable& paper, const std::string& paper_group) {
  const std::size_t blocks = methods.empty() ? 0 : methods[0].scores.size();
  for (const auto& m : methods)
    if (m.scores.size() != blocks)
      throw Error(Exit::software, "{}: {} has {} blocks, {} has {}", title, m.name, m.scores.size(), methods[0].name, blocks);
  std::vector<std::vector<double>> scores;
  for (const auto& m : methods) scores.push_back(m.scores);
  const std::vector<double> rank = blocks > 0 ? friedman_mean_ranks(scores) : std::vector<double>(methods.size(), 0.0);
  std::vector<double> p;
  for (std::size_t i = 0; i < methods.size(); ++i)
    if (i != baseline) p.push_back(wilcoxon_p(methods[i].scores, methods[baseline].scores));
  const std::vector<double> ph = holm(p);
  bool with_paper = false;
  for (const auto& m : methods) with_paper = with_paper || paper.find(paper_group, m.paper_key) != nullptr;
  std::vector<std::string> columns = {"mean", "STD", "Friedman rank", fmt::format("p vs {} (Holm)", methods[baseline].name),
                                      "Cohen's dz"};
  if (with_paper)
    for (const char* c : {"paper mean", "paper STD", "paper rank", "paper H0 (p)", "paper dz"}) columns.emplace_back(c);
  std::vector<std::pair<std::string, std::vector<std::string>>> rows;
  for (std::size_t i = 0, j = 0; i < methods.size(); ++i) {
    const auto& m = methods[i];
    const bool base = i == baseline;
    std::vector<std::string> cells = {
        fmt::format("{:.2f}", 100 * mean_of(m.scores)), fmt::format("{:.2f}", 100 * std_of(m.scores)),
        fmt::format("{:.2f}", rank[i]), base ? "–" : fmt::format("{:.2g}", ph[j]),
        base ? "–" : fmt::format("{:.2f}", cohens_dz(m.scores, methods[baseline].scores))};
    if (!base) ++j;
    if (with_paper) {
      const PaperRow* r = paper.find(paper_group, m.paper_key);
      const auto cell = [](const std::string& s) { return s.empty() ? std::string("–") : s; };
      if (r == nullptr)  // the paper has no such row: dashes, never a read through a null row
        cells.insert(cells.end(), 5, "–");
      else
        for (const std::string* s : {&r->mean, &r->std, &r->rank, &r->h0, &r->dz}) cells.push_back(cell(*s));
    }
    rows.emplace_back(m.name, cells);
  }
  text_table(fmt::format("{} — {} blocks", title, blocks), columns, rows);
  if (with_paper && !paper_noted) {
    paper_noted = true;
    const std::string note = fmt::format("\nPaper columns: {}\n", paper.source);
    fmt::print("{}", note);
    markdown += note;
  }
}

void Report::write(const std::string& dir, const std::string& name) const {
  std::filesystem::create_directories(dir);
  std::ofstream md(dir + "/" + name + ".md"), cv(dir + "/" + name + ".csv");
  md << markdown;
  cv << csv;
  std::vector<std::string> files;
  for (std::size_t k = 0; k < figures.size(); ++k) {
    const Figure& f = figures[k];
    std::vector<plot::ColumnSeries> series;
    for (const auto& [row, values] : f.rows) {
      plot::ColumnSeries c{row, {}};
      for (const double v : values) c.values.push_back(v < 0 ? std::nan("") : 100 * v);  // < 0: not measured
      series.push_back(std::move(c));
    }
    files.push_back(fmt::format("{}-{}.svg", name, k + 1));
    std::ofstream(dir + "/" + files.back()) << plot::column_svg(f.title, "", f.columns, "%", series);
  }
  if (!files.empty()) {
    md << "\nFigures: " << fmt::format("{}", fmt::join(files, ", ")) << " (one per table, in order)\n";
    fmt::print("figures: {}/{{{}}}\n", dir, fmt::join(files, ","));
  }
  if (!md || !cv) throw Error(Exit::usage, "--out: could not write {}/{}.md and .csv (is the folder writable?)", dir, name);
}

}  // namespace myoflow::eval
