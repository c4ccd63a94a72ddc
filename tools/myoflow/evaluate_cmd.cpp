// `myoflow evaluate`: the fixed protocols of DESIGN section 9, run in one process on a dataset
// folder, printing Markdown tables (and writing them with a CSV of every figure):
//
//   3dc-within       per participant: train on `train` (all cycles; a seeded 10 % for early
//                    stopping), test on `test`; reference filter mode; ConvNet on spectrograms,
//                    TSD DNN and LDA on TSD; 11 gestures and the 7-gesture subset
//   kanoga-crossday  per subject: day 1 (all trials) is the labelled source; for each later day
//                    the unlabelled stream is T1 then T2 (each trial's 8 motions in a seeded
//                    random order), the test stream T3 then T4; 150 ms / 50 ms windows at 200 Hz,
//                    no filter, TSD DNN; every method, plus pseudo-label accuracy and retention
//
// Labels of an adaptation stream are read here only to report pseudo-label quality, after the
// method has run (the methods receive adapt::Examples).

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "commands.hpp"
#include "data.hpp"
#include "statistics.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/relabel/quality.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::tool {

namespace {

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

std::string pct(double v) { return v < 0 ? "–" : fmt::format("{:.1f}", 100 * v); }

/// Collects rows, prints them as Markdown and keeps them for the files.
struct Report {
  std::string markdown, csv = "table,row,column,value\n";
  void table(const std::string& title, const std::vector<std::string>& columns,
             const std::vector<std::pair<std::string, std::vector<double>>>& rows) {
    std::string t = fmt::format("\n### {}\n\n| | {} |\n|---|{}\n", title, fmt::join(columns, " | "),
                                [&] {
                                  std::string s;
                                  for (std::size_t i = 0; i < columns.size(); ++i) s += "---|";
                                  return s;
                                }());
    for (const auto& [name, values] : rows) {
      std::vector<std::string> cells;
      for (std::size_t i = 0; i < values.size(); ++i) {
        cells.push_back(pct(values[i]));
        csv += fmt::format("{},{},{},{}\n", title, name, columns[i], values[i]);
      }
      t += fmt::format("| {} | {} |\n", name, fmt::join(cells, " | "));
    }
    fmt::print("{}", t);
    std::fflush(stdout);
    markdown += t;
  }
  /// A table of preformatted cells (no percent scaling).
  void text_table(const std::string& title, const std::vector<std::string>& columns,
                  const std::vector<std::pair<std::string, std::vector<std::string>>>& rows) {
    std::string t = fmt::format("\n### {}\n\n| | {} |\n|---|", title, fmt::join(columns, " | "));
    for (std::size_t i = 0; i < columns.size(); ++i) t += "---|";
    t += "\n";
    for (const auto& [name, cells] : rows) {
      t += fmt::format("| {} | {} |\n", name, fmt::join(cells, " | "));
      for (std::size_t i = 0; i < cells.size(); ++i) csv += fmt::format("{},{},{},{}\n", title, name, columns[i], cells[i]);
    }
    fmt::print("{}", t);
    std::fflush(stdout);
    markdown += t;
  }
  void write(const std::string& dir, const std::string& name) const {
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/" + name + ".md") << markdown;
    std::ofstream(dir + "/" + name + ".csv") << csv;
  }
};

adapt::FitConfig fit_for(const EvaluateOptions& o, adapt::FitConfig f) {
  f.seed = o.seed;
  if (o.max_epochs > 0) f.max_epochs = o.max_epochs;
  return f;
}

double accuracy(model::Network& net, const adapt::Dataset& test) { return adapt::evaluate(net, test).accuracy; }

int run_3dc_within(const EvaluateOptions& o) {
  Report report;
  const std::vector<std::string> archs = o.archs.empty() ? std::vector<std::string>{"lda", "tsd-dnn", "convnet"} : o.archs;
  std::vector<std::string> columns;
  for (auto p : o.participants) columns.push_back(fmt::format("P{}", p));
  columns.push_back("mean");
  for (const int subset : {11, 7}) {
    std::vector<std::pair<std::string, std::vector<double>>> rows;
    for (const auto& arch : archs) {
      std::vector<double> accs;
      for (auto p : o.participants) {
        DataSpec spec;
        spec.features = arch == "convnet" ? "spectrogram" : "tsd";
        spec.filter = "reference";
        const std::string gestures = subset == 7 ? "&gestures=0-4,7,8" : "";
        spec.source = fmt::format("3dc:{}?participant={}&split=train{}", o.data, p, gestures);
        const LoadedData train = load_data(spec);
        const std::vector<std::int32_t> classes = [&] {
          std::set<std::int32_t> s(train.labels.begin(), train.labels.end());
          return std::vector<std::int32_t>(s.begin(), s.end());
        }();
        spec.source = fmt::format("3dc:{}?participant={}&split=test{}", o.data, p, gestures);
        const LoadedData test = load_data(spec, classes);
        const adapt::Dataset tr = labelled_only(train.data, "3dc train"), te = labelled_only(test.data, "3dc test");
        double acc = 0;
        if (arch == "lda") {
          acc = lda_accuracy(tr, te, classes.size());
        } else {
          auto net = make_network(arch, train.shape, classes.size(), o.seed);
          const adapt::FitResult r = adapt::train_supervised(*net, tr, fit_for(o, adapt::FitConfig{}));
          acc = accuracy(*net, te);
          log::info("3dc-within {} gestures, {}, participant {}: {:.2f} % ({} epochs, {:.0f} s)", subset, arch, p,
                    100 * acc, r.epochs, r.seconds);
        }
        accs.push_back(acc);
      }
      accs.push_back(mean(accs));
      rows.emplace_back(arch == "lda" ? "LDA on TSD" : arch == "tsd-dnn" ? "TSD DNN" : "ConvNet (spectrogram)", accs);
    }
    report.table(fmt::format("3dc-within, {} gestures: test accuracy (%)", subset), columns, rows);
  }
  report.write(o.out_dir, "3dc-within");
  return 0;
}

std::map<int, char> placements(const std::string& root) {
  std::map<int, char> out;
  std::ifstream in(root + "/day_placement.csv");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    if (comma != std::string::npos && comma + 1 < line.size()) out[std::stoi(line.substr(0, comma))] = line[comma + 1];
  }
  return out;
}

int run_kanoga_crossday(const EvaluateOptions& o) {
  const std::vector<std::string> all = {"none",    "recalibration",  "adabn", "adabn-last-batch",  "dann",
                                        "dann-reference", "vada", "dirt-t", "mv", "scadann", "scadann-reference",
                                        "scadann-short", "scadann-short-no-look-back"};
  const std::vector<std::string> methods = o.methods.empty() ? all : o.methods;
  const auto place = placements(o.data);
  const auto uri = [&](int subject, int day, const std::string& rest) {
    return fmt::format("kanoga:{}?subject={}&day={}{}", o.data, subject, day, rest);
  };
  DataSpec spec;
  spec.features = "tsd";
  spec.filter = "none";  // the files are already filtered
  std::map<std::string, std::vector<double>> acc_same, acc_other, acc_all;  // method -> per (subject, day)
  std::map<std::string, std::vector<double>> kept_frac, kept_acc;
  std::vector<std::pair<std::string, std::vector<double>>> per_day_rows;
  std::vector<std::string> day_columns;
  for (auto d : o.days) day_columns.push_back(fmt::format("d{}", d));
  day_columns.push_back("mean");
  std::map<std::string, std::vector<std::vector<double>>> per_day;  // method -> day -> subjects
  for (const auto& m : methods) per_day[m].assign(o.days.size(), {});
  // A small data set: every method trains with batches of 64 (the reference's 512 would be one
  // batch per epoch here), early stopping as everywhere.
  const std::size_t batch = 64;
  for (auto subject : o.subjects) {
    spec.source = uri(subject, 1, "");
    const LoadedData day1 = load_data(spec);
    const std::vector<std::int32_t> classes = [&] {
      std::set<std::int32_t> s(day1.labels.begin(), day1.labels.end());
      return std::vector<std::int32_t>(s.begin(), s.end());
    }();
    const adapt::Dataset source = labelled_only(day1.data, "kanoga day 1");
    auto base = make_network("tsd-dnn", day1.shape, classes.size(), o.seed);
    const adapt::FitResult rb = adapt::train_supervised(*base, source, fit_for(o, adapt::fit_config(batch)));
    model::Network::Snapshot base_state;
    base->snapshot(base_state);
    const auto base_opt = std::make_shared<model::AdamState>(rb.optimizer);
    const auto fresh = [&] {
      auto n = make_network("tsd-dnn", day1.shape, classes.size(), o.seed);
      n->restore(base_state);
      return n;
    };
    std::map<std::string, std::vector<adapt::Dataset>> replay;  // scadann: earlier days' pseudo-labels
    for (std::size_t di = 0; di < o.days.size(); ++di) {
      const int day = o.days[di];
      const std::string order = fmt::format("&order=shuffled&seed={}", o.seed * 1000 + static_cast<std::uint64_t>(day));
      spec.source = uri(subject, day, "&trials=1,2" + order);
      const LoadedData stream = load_data(spec, classes);
      spec.source = uri(subject, day, "&trials=3,4" + order);
      const adapt::Dataset test = labelled_only(load_data(spec, classes).data, "kanoga test stream");
      const adapt::Examples& target = stream.data;  // the methods see windows only
      for (const auto& m : methods) {
        auto net = fresh();
        std::vector<std::int32_t> pseudo;
        adapt::FitConfig f = fit_for(o, adapt::fit_config(batch));
        f.resume = base_opt;
        if (m == "none") {
        } else if (m == "recalibration") {
          adapt::train_supervised(*net, labelled_only(stream.data, "kanoga stream"), f);
        } else if (m == "adabn" || m == "adabn-last-batch") {
          adapt::AdaBnConfig c;
          c.mode = m == "adabn" ? adapt::AdaBnMode::full_target : adapt::AdaBnMode::last_batch;
          c.batch = batch;
          c.seed = o.seed;
          adapt::adabn(*net, target, c);
        } else if (m == "dann" || m == "dann-reference") {
          adapt::DannConfig c;
          c.fit = f;
          c.reference_steps = m == "dann-reference";
          adapt::dann(*net, source, target, c);
        } else if (m == "vada" || m == "dirt-t") {
          adapt::VadaConfig c;
          c.fit = f;
          const auto rv = adapt::vada(*net, source, target, c);
          if (m == "dirt-t") {
            adapt::DirtTConfig d;
            d.fit = fit_for(o, adapt::fit_config(batch));
            if (rv.best_epoch >= 0) d.fit.resume = std::make_shared<model::AdamState>(rv.optimizer);
            adapt::dirt_t(*net, target, d);
          }
        } else if (m == "mv") {
          adapt::MvConfig c;
          c.fit = f;
          c.fit.validation_fraction = 0.2;
          adapt::mv(*net, source, target, c, &pseudo);
        } else if (m == "scadann" || m == "scadann-reference" || m.rfind("scadann-short", 0) == 0) {
          adapt::ScadannConfig c;
          c.dann.fit = f;
          c.reference_steps = c.dann.reference_steps = m == "scadann-reference";
          c.fit = fit_for(o, adapt::fit_config(batch, 0.2));
          // Lengths for 1.5 s gestures: 0.5 s buffer, 1 s longest kept instability, 0.25 s look-back
          // (or none: these streams switch motion abruptly, with no reaction delay to look back over).
          if (m.rfind("scadann-short", 0) == 0)
            c.heuristic = relabel::stability_config_from_seconds(0.5, 1.0, 0.25, 0.05, 0.65, m == "scadann-short");
          const auto r = adapt::scadann(*net, source, target, replay[m], c);
          pseudo = r.pseudo_labels;
          replay[m].push_back(r.pseudo_labelled);
        } else {
          throw Error(Exit::usage, "--methods: {} is not one of {}", m, fmt::join(all, ", "));
        }
        const double acc = accuracy(*net, test);
        acc_all[m].push_back(acc);
        (place.count(day) && place.at(day) == place.at(1) ? acc_same : acc_other)[m].push_back(acc);
        per_day[m][di].push_back(acc);
        if (!pseudo.empty()) {
          const auto q = relabel::pseudo_label_quality(pseudo.data(), stream.data.y.data(), pseudo.size());
          kept_frac[m].push_back(q.retention());
          kept_acc[m].push_back(q.accuracy());
        }
        log::info("kanoga-crossday subject {} day {} {}: {:.2f} %", subject, day, m, 100 * acc);
      }
    }
  }
  Report report;
  std::vector<std::pair<std::string, std::vector<double>>> rows, quality;
  for (const auto& m : methods) {
    rows.emplace_back(m, std::vector<double>{mean(acc_all[m]), acc_same[m].empty() ? -1 : mean(acc_same[m]),
                                             acc_other[m].empty() ? -1 : mean(acc_other[m])});
    std::vector<double> days;
    for (const auto& v : per_day[m]) days.push_back(mean(v));
    days.push_back(mean(days));
    per_day_rows.emplace_back(m, days);
    if (!kept_frac[m].empty()) quality.emplace_back(m, std::vector<double>{mean(kept_frac[m]), mean(kept_acc[m])});
  }
  report.table("kanoga-crossday: mean test accuracy over subjects and days (%)",
               {"all days", "placement as day 1", "other placement"}, rows);
  report.table("kanoga-crossday: accuracy per day, mean over subjects (%)", day_columns, per_day_rows);
  if (!quality.empty())
    report.table("kanoga-crossday: pseudo-labels on the adaptation stream (%)", {"windows kept", "kept correct"}, quality);
  // The paper's statistics over the (subject, day) blocks, each method against no calibration.
  if (acc_all.count("none") > 0 && methods.size() > 1) {
    std::vector<std::vector<double>> scores;
    for (const auto& m : methods) scores.push_back(acc_all[m]);
    const std::vector<double> rank = friedman_mean_ranks(scores);
    std::vector<double> p;
    std::vector<std::string> compared;
    for (const auto& m : methods)
      if (m != "none") {
        p.push_back(wilcoxon_p(acc_all[m], acc_all["none"]));
        compared.push_back(m);
      }
    const std::vector<double> ph = holm(p);
    std::vector<std::pair<std::string, std::vector<std::string>>> stats;
    for (std::size_t i = 0; i < methods.size(); ++i) {
      const auto& m = methods[i];
      const auto at = std::find(compared.begin(), compared.end(), m);
      const bool base = at == compared.end();
      const std::size_t j = static_cast<std::size_t>(at - compared.begin());
      stats.emplace_back(m, std::vector<std::string>{
                                fmt::format("{:.2f}", rank[i]),
                                base ? "–" : fmt::format("{:+.1f}", 100 * (mean(acc_all[m]) - mean(acc_all["none"]))),
                                base ? "–" : fmt::format("{:.2g}", ph[j]),
                                base ? "–" : fmt::format("{:.2f}", cohens_dz(acc_all[m], acc_all["none"]))});
    }
    report.text_table(fmt::format("kanoga-crossday: Friedman mean rank over {} (subject, day) blocks; against no "
                                  "calibration: difference (points), Wilcoxon p (Holm), Cohen's dz",
                                  acc_all["none"].size()),
                      {"mean rank", "Δ vs none", "p (Holm)", "dz"}, stats);
  }
  for (const auto& m : methods)
    for (std::size_t i = 0; i < acc_all[m].size(); ++i)
      report.csv += fmt::format("per block,{},{},{}\n", m, i, acc_all[m][i]);
  report.write(o.out_dir, "kanoga-crossday");
  return 0;
}

}  // namespace

int run_evaluate(const EvaluateOptions& o) {
  if (o.data.empty()) throw Error(Exit::usage, "--data is required: the dataset's root folder");
  if (o.protocol == "3dc-within") return run_3dc_within(o);
  if (o.protocol == "kanoga-crossday") return run_kanoga_crossday(o);
  throw Error(Exit::usage, "--protocol {} is not one of 3dc-within, kanoga-crossday", o.protocol);
}

}  // namespace myoflow::tool
