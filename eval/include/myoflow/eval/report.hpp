#pragma once
// The tables `myoflow eval` prints and writes: Markdown on stdout and in <out>/<protocol>.md,
// every figure also in <out>/<protocol>.csv (table,row,column,value). A comparison table lays
// methods out as the paper's tables do — mean, STD, Friedman rank, Holm-corrected Wilcoxon p
// against a baseline, Cohen's dz — with the paper's own figures beside ours where it has them.
// Every table of accuracies is also drawn (myoflow::plot): <out>/<protocol>-<k>.svg.

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace myoflow::eval {

/// One row of a paper table, as printed there (strings: "N/A", "<0.00001" and "1" stay as they
/// are); "" where the paper does not give the figure.
struct PaperRow {
  std::string mean, std, rank, h0, dz;
};
/// tools/myoflow/paper/<protocol>.csv: lines `group,row,mean,std,rank,h0,dz`, '#' comments; the
/// first comment line says which table of the paper it is (its \label).
struct PaperTable {
  std::string source;                                          // the first comment line
  std::map<std::pair<std::string, std::string>, PaperRow> rows;  // (group, row) -> figures
  const PaperRow* find(const std::string& group, const std::string& row) const;
};
/// Reads `dir`/<protocol>.csv; an empty table when there is none (a protocol the paper does
/// not have); Error(data) naming file:line for a malformed line.
PaperTable read_paper_table(const std::string& dir, const std::string& protocol);

/// A method compared in a comparison table: its name in the table, its key in the paper table,
/// its accuracy on every block (block b is the same participant/session for every method).
struct MethodScores {
  std::string name, paper_key;
  std::vector<double> scores;
};

struct Report {
  std::string markdown, csv = "table,row,column,value\n";
  /// Every table() also becomes a figure: <name>-<k>.svg, a column per row and table column.
  struct Figure {
    std::string title;
    std::vector<std::string> columns;
    std::vector<std::pair<std::string, std::vector<double>>> rows;
  };
  std::vector<Figure> figures;
  bool paper_noted = false;  // the paper's source is printed under the first table that quotes it
  /// Accuracies (0..1) printed as percent; a negative value prints as "–".
  void table(const std::string& title, const std::vector<std::string>& columns,
             const std::vector<std::pair<std::string, std::vector<double>>>& rows);
  /// Preformatted cells.
  void text_table(const std::string& title, const std::vector<std::string>& columns,
                  const std::vector<std::pair<std::string, std::vector<std::string>>>& rows);
  /// Mean, STD (population, as NumPy's std), Friedman mean rank over the blocks, Wilcoxon p
  /// against methods[baseline] with Holm's correction over the others, Cohen's dz; then the
  /// paper's figures for (paper_group, paper_key) when `paper` has the group.
  void comparison(const std::string& title, const std::vector<MethodScores>& methods, std::size_t baseline,
                  const PaperTable& paper, const std::string& paper_group);
  /// <dir>/<name>.md, <name>.csv and each figure as <name>-<k>.svg (k from 1, listed in the .md).
  void write(const std::string& dir, const std::string& name) const;
};

double mean_of(const std::vector<double>& v);
double std_of(const std::vector<double>& v);  // population (ddof 0)

}  // namespace myoflow::eval
