// The offline protocols of `myoflow eval` (protocols.hpp): 3dc-within and kanoga-crossday here,
// the Long-term 3DC ones in longterm3dc.cpp.
//
// Participants (subjects) are independent jobs over --jobs worker threads (jobs.hpp); the tables
// are assembled in participant order afterwards, so they do not depend on --jobs. Labels of an
// adaptation stream are read here only to report pseudo-label quality, after the method has run
// (the methods receive adapt::Examples).

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "myoflow/eval/protocols.hpp"
#include "myoflow/eval/data.hpp"
#include "myoflow/eval/jobs.hpp"
#include "myoflow/eval/methods.hpp"
#include "myoflow/eval/report.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/model/threads.hpp"
#include "myoflow/plot/columns.hpp"
#include "myoflow/plot/confusion.hpp"
#include "myoflow/plot/lines.hpp"
#include "myoflow/relabel/quality.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::eval {

namespace {

/// One row of the 3dc-within tables: a classifier on a feature set.
struct Classifier {
  std::string key, name, arch, set;
};
const std::vector<Classifier>& classifiers() {
  static const std::vector<Classifier> all = {
      {"convnet", "ConvNet (spectrogram)", "convnet", "spectrogram"},
      {"tsd-dnn", "TSD DNN", "tsd-dnn", "tsd"},
      {"lda-td", "LDA on TD", "lda", "td"},
      {"lda-ninapro", "LDA on NinaPro", "lda", "ninapro"},
      {"lda-sampen", "LDA on SampEn pipeline", "lda", "sampen_pipeline"},
      {"lda-lsf9", "LDA on LSF9", "lda", "lsf9"},
      {"lda-tdpsd", "LDA on TDPSD", "lda", "tdpsd_paper"},
      {"lda-tsd", "LDA on TSD", "lda", "tsd"}};
  return all;
}

std::vector<Classifier> selected_classifiers(const std::vector<std::string>& archs) {
  if (archs.empty()) return classifiers();
  std::vector<Classifier> out;
  for (std::string a : archs) {
    if (a == "lda") a = "lda-tsd";  // the name before every appendix set was here
    const auto it = std::find_if(classifiers().begin(), classifiers().end(), [&](const auto& c) { return c.key == a; });
    if (it == classifiers().end()) {
      std::vector<std::string> keys;
      for (const auto& c : classifiers()) keys.push_back(c.key);
      throw Error(Exit::usage, "--archs: {} is not one of {}", a, fmt::join(keys, ", "));
    }
    out.push_back(*it);
  }
  return out;
}

/// --data for 3dc-within: a 3DC root (Participant<N>/), or a bundle (`bundled`, `bundled:[file]`,
/// a .myob file), which is one participant's train and test blocks.
struct ThreeDcData {
  bool bundle = false;
  std::string path;
  std::string uri(int participant, const std::string& split, const std::string& cycles) const {
    const std::string c = cycles.empty() ? "" : "&cycles=" + cycles;
    return bundle ? fmt::format("bundled:{}?split={}{}", path, split, c)
                  : fmt::format("3dc:{}?participant={}&split={}{}", path, participant, split, c);
  }
};
ThreeDcData three_dc_data(const std::string& data) {
  if (data == "bundled") return {true, ""};
  if (data.rfind("bundled:", 0) == 0) return {true, data.substr(8)};
  if (data.size() > 5 && data.substr(data.size() - 5) == ".myob") return {true, data};
  return {false, data};
}

std::vector<std::int32_t> ids_found(const std::vector<std::int32_t>& labels, const std::set<std::int32_t>& keep) {
  std::set<std::int32_t> s;
  for (auto v : labels)
    if (v >= 0 && (keep.empty() || keep.count(v) > 0)) s.insert(v);
  return {s.begin(), s.end()};
}

}  // namespace

int run_3dc_within(const ProtocolOptions& o) {
  const ThreeDcData src = three_dc_data(o.data);
  std::vector<int> participants = o.participants;
  if (src.bundle && participants != std::vector<int>{1}) {
    log::info("3dc-within: --data is a bundle, which holds one participant (3DC Participant1): running P1 only");
    participants = {1};
  }
  if (o.quick && !o.lists_given) participants.resize(std::min<std::size_t>(participants.size(), 1));
  const std::vector<Classifier> cls = selected_classifiers(o.archs);
  std::vector<std::string> sets;
  for (const auto& c : cls)
    if (std::find(sets.begin(), sets.end(), c.set) == sets.end()) sets.push_back(c.set);
  // Quick: two training cycles, one test cycle (all 11 gestures, so both tables keep their shape).
  const std::string train_cycles = o.quick ? "0,1" : "", test_cycles = o.quick ? "0" : "";
  const std::vector<std::pair<int, std::set<std::int32_t>>> subsets = {{11, {}}, {7, {0, 1, 2, 3, 4, 7, 8}}};
  // acc[participant][subset][classifier]
  std::vector<std::vector<std::vector<double>>> acc(participants.size(),
                                                    std::vector<std::vector<double>>(subsets.size(), std::vector<double>(cls.size())));
  Progress progress("3dc-within", participants.size() * (1 + subsets.size() * cls.size()));
  run_jobs(participants.size(), o.jobs, [&](std::size_t pi) {
    const int p = participants[pi];
    DataSpec spec;
    spec.filter = "reference";
    spec.source = src.uri(p, "train", train_cycles);
    const std::vector<LoadedData> train = load_sets(spec, sets);
    spec.source = src.uri(p, "test", test_cycles);
    const std::vector<LoadedData> test = load_sets(spec, sets);
    progress.step(fmt::format("P{} features", p));
    for (std::size_t si = 0; si < subsets.size(); ++si) {
      const std::vector<std::int32_t> classes = ids_found(train.at(0).labels, subsets[si].second);
      for (std::size_t ci = 0; ci < cls.size(); ++ci) {
        const auto& c = cls[ci];
        const std::size_t s = static_cast<std::size_t>(std::find(sets.begin(), sets.end(), c.set) - sets.begin());
        const adapt::Dataset tr = with_classes(train[s], classes, "3dc train"), te = with_classes(test[s], classes, "3dc test");
        double a = 0;
        if (c.arch == "lda") {
          a = lda_accuracy(tr, te, classes.size());
        } else {
          auto net = make_network(c.arch, train[s].shape, classes.size(), o.seed);
          adapt::FitConfig f;
          f.seed = o.seed;
          if (o.max_epochs > 0) f.max_epochs = o.max_epochs;
          const adapt::FitResult r = adapt::train_supervised(*net, tr, f);
          a = adapt::evaluate(*net, te).accuracy;
          log::debug("3dc-within {} gestures, {}, participant {}: {:.2f} % ({} epochs, {:.0f} s)", subsets[si].first,
                     c.key, p, 100 * a, r.epochs, r.seconds);
        }
        acc[pi][si][ci] = a;
        progress.step(fmt::format("P{} {} gestures {}: {:.1f} %", p, subsets[si].first, c.key, 100 * a));
      }
    }
  });
  progress.finish();

  Report report;
  const PaperTable paper = read_paper_table(o.paper_dir, "3dc-within");
  std::vector<std::string> columns;
  for (auto p : participants) columns.push_back(fmt::format("P{}", p));
  columns.push_back("mean");
  const std::size_t baseline =
      static_cast<std::size_t>(std::find_if(cls.begin(), cls.end(), [](const auto& c) { return c.key == "convnet"; }) - cls.begin()) %
      cls.size();
  for (std::size_t si = 0; si < subsets.size(); ++si) {
    std::vector<std::pair<std::string, std::vector<double>>> rows;
    std::vector<MethodScores> compared;
    for (std::size_t ci = 0; ci < cls.size(); ++ci) {
      std::vector<double> v;
      for (std::size_t pi = 0; pi < participants.size(); ++pi) v.push_back(acc[pi][si][ci]);
      compared.push_back({cls[ci].name, cls[ci].key, v});
      v.push_back(mean_of(v));
      rows.emplace_back(cls[ci].name, v);
    }
    const int g = subsets[si].first;
    report.table(fmt::format("3dc-within, {} gestures: test accuracy per participant (%)", g), columns, rows);
    report.comparison(fmt::format("3dc-within, {} gestures: over participants (%), against {}", g, cls[baseline].name),
                      compared, baseline, paper, std::to_string(g));
  }
  report.write(o.out_dir, "3dc-within");
  return 0;
}

namespace {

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

}  // namespace

SubjectResult kanoga_subject(const ProtocolOptions& o, const std::vector<std::string>& methods, const std::vector<int>& days,
                             int subject, Progress& progress) {
  const auto uri = [&](int day, const std::string& rest) {
    return fmt::format("kanoga:{}?subject={}&day={}{}", o.data, subject, day, rest);
  };
  DataSpec spec;
  spec.features = "tsd";
  spec.filter = "none";  // the files are already filtered
  // A small data set: every method trains with batches of 64 (the reference's 512 would be one
  // batch per epoch here), early stopping as everywhere.
  const std::size_t batch = 64;
  spec.source = uri(1, "");
  const LoadedData day1 = load_data(spec);
  const std::vector<std::int32_t> classes = ids_found(day1.labels, {});
  const adapt::Dataset source = labelled_only(day1.data, "kanoga day 1");
  auto base = make_network("tsd-dnn", day1.shape, classes.size(), o.seed);
  adapt::FitConfig bf = adapt::fit_config(batch);
  bf.seed = o.seed;
  if (o.max_epochs > 0) bf.max_epochs = o.max_epochs;
  const adapt::FitResult rb = adapt::train_supervised(*base, source, bf);
  model::Network::Snapshot base_state;
  base->snapshot(base_state);
  const auto base_opt = std::make_shared<model::AdamState>(rb.optimizer);
  progress.step(fmt::format("subject {} day 1 trained", subject));
  SubjectResult out;
  out.classes = classes;
  std::map<std::string, std::vector<adapt::Dataset>> replay;  // scadann: earlier days' pseudo-labels
  for (const int day : days) {
    const std::string order = fmt::format("&order=shuffled&seed={}", o.seed * 1000 + static_cast<std::uint64_t>(day));
    spec.source = uri(day, "&trials=1,2" + order);
    const LoadedData stream = load_data(spec, classes);
    spec.source = uri(day, "&trials=3,4" + order);
    const adapt::Dataset test = labelled_only(load_data(spec, classes).data, "kanoga test stream");
    const adapt::Dataset stream_labelled = labelled_only(stream.data, "kanoga stream");
    for (const auto& m : methods) {
      auto net = make_network("tsd-dnn", day1.shape, classes.size(), o.seed);
      net->restore(base_state);
      MethodInputs in;
      in.source = &source;
      in.target = &stream.data;  // the methods see windows only
      in.target_labelled = &stream_labelled;
      in.replay = &replay[m];
      in.optimizer = base_opt;
      in.batch = batch;
      in.seed = o.seed;
      in.max_epochs = o.max_epochs;
      const std::vector<std::int32_t> pseudo = run_method(m, *net, in);
      const adapt::Evaluation ev = adapt::evaluate(*net, test);
      const double a = ev.accuracy;
      out.acc[m].push_back(a);
      auto& cm = out.confusion[m];
      cm.resize(ev.confusion.size(), 0);
      for (std::size_t i = 0; i < cm.size(); ++i) cm[i] += ev.confusion[i];
      if (!pseudo.empty()) {
        const auto q = relabel::pseudo_label_quality(pseudo.data(), stream.data.y.data(), pseudo.size());
        out.quality[m].emplace_back(q.retention(), q.accuracy());
      }
      log::debug("kanoga-crossday subject {} day {} {}: {:.2f} %", subject, day, m, 100 * a);
      progress.step(fmt::format("subject {} day {} {}: {:.1f} %", subject, day, m, 100 * a));
    }
  }
  return out;
}

namespace {

// The figures beside kanoga-crossday's tables: accuracy per day for each method (no calibration
// and recalibration dashed: the floor and the ceiling), each method's gain over no calibration
// per subject, and a confusion matrix per method over every subject and day.
void write_crossday_figures(const std::string& dir, const std::vector<std::string>& methods, const std::vector<int>& days,
                            const std::vector<int>& subjects, const std::vector<SubjectResult>& results,
                            const std::vector<std::pair<std::string, std::vector<double>>>& per_day_rows) {
  std::vector<std::string> day_names;
  for (const int d : days) day_names.push_back(fmt::format("day {}", d));
  std::vector<plot::LineSeries> lines;
  for (const auto& [m, v] : per_day_rows) {
    plot::LineSeries s{m, {}, m == "none" || m == "recalibration", static_cast<int>(lines.size())};
    for (std::size_t i = 0; i < days.size(); ++i) s.y.push_back(100 * v[i]);
    lines.push_back(s);
  }
  std::vector<std::string> files = {"kanoga-crossday-days.svg"};
  std::ofstream(dir + "/" + files.back()) << plot::line_svg(
      fmt::format("kanoga-crossday: test accuracy per day, mean over {} subject(s); day 1 is the labelled one",
                  subjects.size()),
      "day of use (the armband put on again each day)", day_names, "test accuracy (%)", lines);
  if (std::find(methods.begin(), methods.end(), "none") != methods.end()) {
    std::vector<std::string> subject_names;
    for (const int s : subjects) subject_names.push_back(fmt::format("subject {}", s));
    std::vector<plot::ColumnSeries> gains;
    for (std::size_t k = 0; k < methods.size(); ++k) {  // each method in its colour of the line chart
      const std::string& m = methods[k];
      if (m == "none") continue;
      plot::ColumnSeries c{m, {}, static_cast<int>(k)};
      for (const auto& r : results) c.values.push_back(100 * (mean_of(r.acc.at(m)) - mean_of(r.acc.at("none"))));
      gains.push_back(c);
    }
    files.push_back("kanoga-crossday-gain.svg");
    std::ofstream(dir + "/" + files.back()) << plot::column_svg(
        "kanoga-crossday: gain over no calibration, mean over the days", "subject", subject_names,
        "accuracy minus no calibration's (points)", gains);
  }
  if (!results.empty()) {
    std::vector<std::string> class_names;
    for (const auto c : results.front().classes) class_names.push_back(std::to_string(c));
    for (const auto& m : methods) {
      std::vector<std::uint64_t> sum;
      for (const auto& r : results) {
        const auto& cm = r.confusion.at(m);
        sum.resize(cm.size(), 0);
        for (std::size_t i = 0; i < cm.size(); ++i) sum[i] += cm[i];
      }
      files.push_back(fmt::format("kanoga-crossday-confusion-{}.svg", m));
      std::ofstream(dir + "/" + files.back()) << plot::confusion_svg(
          fmt::format("kanoga-crossday: {} on the test trials of every subject and day", m), class_names, sum);
    }
  }
  fmt::print("figures: {}/{{{}}}\n", dir, fmt::join(files, ","));
}

}  // namespace

int run_kanoga_crossday(const ProtocolOptions& o) {
  const std::vector<std::string> methods = o.methods.empty() ? method_names() : o.methods;
  for (const auto& m : methods)
    if (std::find(method_names().begin(), method_names().end(), m) == method_names().end())
      throw Error(Exit::usage, "--methods: {} is not one of {}", m, fmt::join(method_names(), ", "));
  std::vector<int> subjects = o.subjects, days = o.days;
  if (o.quick && !o.lists_given) {  // one subject, two days
    subjects.resize(std::min<std::size_t>(subjects.size(), 1));
    days.resize(std::min<std::size_t>(days.size(), 2));
  }
  const auto place = placements(o.data);
  std::vector<SubjectResult> results(subjects.size());
  Progress progress("kanoga-crossday", subjects.size() * (1 + days.size() * methods.size()));
  run_jobs(subjects.size(), o.jobs,
           [&](std::size_t i) { results[i] = kanoga_subject(o, methods, days, subjects[i], progress); });
  progress.finish();

  // Blocks are (subject, day), subject-major, the same order for every method.
  std::map<std::string, std::vector<double>> acc_same, acc_other, acc_all, kept_frac, kept_acc;
  std::map<std::string, std::vector<std::vector<double>>> per_day;  // method -> day -> subjects
  for (const auto& m : methods) per_day[m].assign(days.size(), {});
  for (const auto& r : results)
    for (const auto& m : methods) {
      for (std::size_t di = 0; di < days.size(); ++di) {
        const double a = r.acc.at(m).at(di);
        acc_all[m].push_back(a);
        const bool same = place.count(days[di]) > 0 && place.count(1) > 0 && place.at(days[di]) == place.at(1);
        (same ? acc_same : acc_other)[m].push_back(a);
        per_day[m][di].push_back(a);
      }
      if (r.quality.count(m) > 0)
        for (const auto& [kept, right] : r.quality.at(m)) {
          kept_frac[m].push_back(kept);
          kept_acc[m].push_back(right);
        }
    }
  Report report;
  std::vector<std::pair<std::string, std::vector<double>>> rows, quality, per_day_rows;
  std::vector<std::string> day_columns;
  for (auto d : days) day_columns.push_back(fmt::format("d{}", d));
  day_columns.push_back("mean");
  for (const auto& m : methods) {
    rows.emplace_back(m, std::vector<double>{mean_of(acc_all[m]), acc_same[m].empty() ? -1 : mean_of(acc_same[m]),
                                             acc_other[m].empty() ? -1 : mean_of(acc_other[m])});
    std::vector<double> d;
    for (const auto& v : per_day[m]) d.push_back(mean_of(v));
    d.push_back(mean_of(d));
    per_day_rows.emplace_back(m, d);
    if (!kept_frac[m].empty()) quality.emplace_back(m, std::vector<double>{mean_of(kept_frac[m]), mean_of(kept_acc[m])});
  }
  report.table("kanoga-crossday: mean test accuracy over subjects and days (%)",
               {"all days", "placement as day 1", "other placement"}, rows);
  report.table("kanoga-crossday: accuracy per day, mean over subjects (%)", day_columns, per_day_rows);
  if (!quality.empty())
    report.table("kanoga-crossday: pseudo-labels on the adaptation stream (%)", {"windows kept", "kept correct"}, quality);
  const auto none = std::find(methods.begin(), methods.end(), "none");
  if (none != methods.end() && methods.size() > 1) {
    std::vector<MethodScores> compared;
    for (const auto& m : methods) compared.push_back({m, m, acc_all[m]});
    report.comparison("kanoga-crossday: over (subject, day) blocks (%), against no calibration", compared,
                      static_cast<std::size_t>(none - methods.begin()), PaperTable{}, "");
  }
  for (const auto& m : methods)
    for (std::size_t i = 0; i < acc_all[m].size(); ++i)
      report.csv += fmt::format("per block,{},{},{}\n", m, i, acc_all[m][i]);
  report.write(o.out_dir, "kanoga-crossday");
  write_crossday_figures(o.out_dir, methods, days, subjects, results, per_day_rows);
  return 0;
}

}  // namespace myoflow::eval
