// `myoflow eval longterm3dc-offline|longterm3dc-dynamic`: the paper's Long-term 3DC protocols
// (reference notes sections 12-13) on a tree in that dataset's layout (docs/ingest.md).
//
// Participants are every Participant<P> folder but 10 and 11 (they did not finish); for
// Participant0 and Participant2 the authors drop day 1 (Training1, Evaluation2, Evaluation3:
// one training cycle only) and their later days move down one index, as here. Sessions are
// ordered by number, never by listing order. Batch sizes are the ones the authors' scripts pass
// for this dataset (reference_batch below); early stopping is on a seeded 10 % (the methods:
// their own validation splits, methods.cpp).

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "myoflow/eval/data.hpp"
#include "myoflow/eval/jobs.hpp"
#include "myoflow/eval/methods.hpp"
#include "myoflow/eval/protocols.hpp"
#include "myoflow/eval/report.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::eval {

namespace {

const std::vector<std::string> paper_methods = {"none", "dann", "vada", "dirt-t", "adabn", "mv", "scadann"};
// The batch sizes the authors' mains pass on this dataset (reference notes, "Batch size"):
// supervised training 128; adapting to a training session: DANN and AdaBN 128, VADA and DIRT-T
// 512, MV 256, SCADANN 64; adapting to an evaluation recording: MV 256, every other method 512.
// A batch larger than the data is clamped to it (adapt/loop.cpp).
constexpr std::size_t supervised_batch = 128;
std::size_t reference_batch(const std::string& method, bool training_session) {
  const auto is = [&](const char* family) { return method.rfind(family, 0) == 0; };  // dann-reference: dann
  if (is("mv")) return 256;
  if (!training_session) return 512;
  if (is("vada") || is("dirt-t")) return 512;
  if (is("scadann")) return 64;
  return 128;
}

struct Net {
  std::string key, name, set;
};
std::vector<Net> selected_nets(const std::vector<std::string>& archs) {
  const std::vector<Net> all = {{"convnet", "Spectrogram ConvNet", "spectrogram"}, {"tsd-dnn", "TSD DNN", "tsd"}};
  if (archs.empty()) return all;
  std::vector<Net> out;
  for (const auto& a : archs) {
    const auto it = std::find_if(all.begin(), all.end(), [&](const Net& n) { return n.key == a; });
    if (it == all.end()) throw Error(Exit::usage, "--archs: {} is not one of convnet, tsd-dnn (the Long-term 3DC tables)", a);
    out.push_back(*it);
  }
  return out;
}

std::vector<std::string> selected_methods(const ProtocolOptions& o, std::vector<std::string> defaults) {
  const std::vector<std::string> m = o.methods.empty() ? defaults : o.methods;
  if (std::find(m.begin(), m.end(), "none") == m.end())
    throw Error(Exit::usage, "--methods must include none: every table compares against no calibration");
  for (const auto& x : m)
    if (x != "recalibration-scadann" && std::find(method_names().begin(), method_names().end(), x) == method_names().end())
      throw Error(Exit::usage, "--methods: {} is not one of {}, recalibration-scadann", x, fmt::join(method_names(), ", "));
  return m;
}

/// Participants (every folder found but 10 and 11, or --participants) and, per participant, its
/// days: the numbers T of its Training<T> folders, in order, the authors' dropped day 1 of
/// Participant0 and Participant2 left out.
std::vector<int> participants_of(const ProtocolOptions& o) {
  if (o.participants_given) return o.participants;
  std::set<int> found;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(o.data, ec)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && n.rfind("Participant", 0) == 0 && n.size() > 11 &&
        n.find_first_not_of("0123456789", 11) == std::string::npos)
      found.insert(std::stoi(n.substr(11)));
  }
  if (ec) throw Error(Exit::data, "{}: cannot list the folder: {}", o.data, ec.message());
  found.erase(10);
  found.erase(11);
  if (found.empty())
    throw Error(Exit::data, "{}: holds no Participant<P> folder; --data is the Long-term 3DC root (docs/ingest.md)", o.data);
  std::vector<int> out(found.begin(), found.end());
  if (o.quick && !o.lists_given) out.resize(1);
  return out;
}

std::vector<int> days_of(const ProtocolOptions& o, int participant) {
  std::set<int> t;
  const auto dir = std::filesystem::path(o.data) / fmt::format("Participant{}", participant);
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("Training", 0) == 0 && n.size() > 8 && n.find_first_not_of("0123456789", 8) == std::string::npos)
      t.insert(std::stoi(n.substr(8)));
  }
  if (ec) throw Error(Exit::data, "{}: cannot list the folder: {}", dir.string(), ec.message());
  if (participant == 0 || participant == 2) t.erase(1);
  std::vector<int> out(t.begin(), t.end());
  if (o.quick && out.size() > 2) out.resize(2);
  if (out.empty()) throw Error(Exit::data, "{}: holds no Training<T> folder", dir.string());
  return out;
}

struct Loader {
  const ProtocolOptions& o;
  int participant;
  std::vector<std::string> sets;
  /// Both feature sets of one session (cycles/gestures apply to training sessions only).
  std::vector<LoadedData> operator()(const std::string& session, const std::string& cycles, const std::string& gestures,
                                     const std::vector<std::int32_t>& classes) const {
    DataSpec spec;
    spec.filter = "reference";
    spec.source = fmt::format("longterm3dc:{}?participant={}&session={}{}{}", o.data, participant, session,
                              cycles.empty() ? "" : "&cycles=" + cycles, gestures.empty() ? "" : "&gestures=" + gestures);
    return load_sets(spec, sets, classes);
  }
};

std::unique_ptr<model::Network> train_on(const Net& n, const LoadedData& d, std::size_t classes, const ProtocolOptions& o,
                                         std::shared_ptr<model::AdamState>* optimizer) {
  auto net = make_network(n.key, d.shape, classes, o.seed);
  adapt::FitConfig f = adapt::fit_config(supervised_batch);
  f.seed = o.seed;
  if (o.max_epochs > 0) f.max_epochs = o.max_epochs;
  const adapt::FitResult r = adapt::train_supervised(*net, labelled_only(d.data, "long-term 3DC training session"), f);
  if (optimizer != nullptr) *optimizer = std::make_shared<model::AdamState>(r.optimizer);
  return net;
}

/// A copy of a trained network (same architecture and weights).
std::unique_ptr<model::Network> copy_of(const Net& n, model::Network& trained, const LoadedData& d, std::size_t classes,
                                        std::uint64_t seed) {
  model::Network::Snapshot s;
  trained.snapshot(s);
  auto net = make_network(n.key, d.shape, classes, seed);
  net->restore(s);
  return net;
}

/// acc[block][method] for one table; blocks are participants.
using Scores = std::map<std::string, std::map<std::string, double>>;  // group -> method -> accuracy

double run_one(const std::string& m, const Net& n, model::Network& base, const LoadedData& shape_of,
               std::size_t classes, const adapt::Dataset& source, const LoadedData& target, const adapt::Dataset& test,
               std::vector<adapt::Dataset>& replay, std::shared_ptr<model::AdamState> opt, const ProtocolOptions& o,
               bool per_recording) {
  auto net = copy_of(n, base, shape_of, classes, o.seed);
  const adapt::Dataset target_labelled = adapt::kept(target.data, target.data.y);
  MethodInputs in;
  in.source = &source;
  in.target = &target.data;  // windows only
  in.target_labelled = &target_labelled;
  in.replay = &replay;
  in.optimizer = std::move(opt);
  in.batch = reference_batch(m, per_recording);  // per recording: a training session's protocol
  in.seed = o.seed;
  in.max_epochs = o.max_epochs;
  in.per_recording = per_recording;
  run_method(m, *net, in);
  return adapt::evaluate(*net, test).accuracy;
}

std::vector<std::int32_t> classes_of(const LoadedData& d) {
  std::set<std::int32_t> s;
  for (auto v : d.labels)
    if (v >= 0) s.insert(v);
  return {s.begin(), s.end()};
}

/// Lays out the collected scores: one comparison per group, in `groups` order.
void report_groups(Report& report, const std::string& protocol, const std::vector<std::pair<std::string, std::string>>& groups,
                   const std::vector<Scores>& per_participant, const std::vector<std::string>& methods,
                   const std::string& baseline, const PaperTable& paper) {
  for (const auto& [group, title] : groups) {
    std::vector<MethodScores> rows;
    for (const auto& m : methods) {
      MethodScores r{m, m, {}};
      for (const auto& p : per_participant) {
        const auto g = p.find(group);
        if (g != p.end() && g->second.count(m) > 0) r.scores.push_back(g->second.at(m));
      }
      if (!r.scores.empty()) rows.push_back(r);
    }
    if (rows.empty()) continue;
    const auto b = std::find_if(rows.begin(), rows.end(), [&](const MethodScores& r) { return r.name == baseline; });
    report.comparison(fmt::format("{}: {} (%)", protocol, title), rows, b == rows.end() ? 0 : static_cast<std::size_t>(b - rows.begin()),
                      paper, group);
  }
}

}  // namespace

int run_longterm3dc_offline(const ProtocolOptions& o) {
  const std::vector<Net> nets = selected_nets(o.archs);
  const std::vector<std::string> methods = selected_methods(o, paper_methods);
  const std::vector<int> participants = participants_of(o);
  std::vector<std::vector<int>> days(participants.size());
  std::size_t steps = 0;
  for (std::size_t i = 0; i < participants.size(); ++i) {
    days[i] = days_of(o, participants[i]);
    steps += 2 * nets.size() * (1 + (days[i].size() - 1) * methods.size());
  }
  const std::vector<std::pair<int, std::string>> subsets = {{11, "0-10"}, {7, "0-4,7,8"}};
  std::vector<Scores> scores(participants.size());
  Progress progress("longterm3dc-offline", steps);
  run_jobs(participants.size(), o.jobs, [&](std::size_t pi) {
    const int p = participants[pi];
    Loader load{o, p, {}};
    for (const auto& n : nets) load.sets.push_back(n.set);
    for (const auto& [g, gestures] : subsets) {
      const auto train = load(fmt::format("training{}", days[pi][0]), "0,2", gestures, {});
      const std::vector<std::int32_t> classes = classes_of(train[0]);
      const auto test0 = load(fmt::format("training{}", days[pi][0]), "3", gestures, classes);
      for (std::size_t ni = 0; ni < nets.size(); ++ni) {
        const Net& n = nets[ni];
        std::shared_ptr<model::AdamState> opt;
        auto base = train_on(n, train[ni], classes.size(), o, &opt);
        const adapt::Dataset source = labelled_only(train[ni].data, "Training0");
        scores[pi][fmt::format("{} {} session 0", g, n.key)]["none"] =
            adapt::evaluate(*base, labelled_only(test0[ni].data, "Training0 cycle 3")).accuracy;
        progress.step(fmt::format("P{} {} gestures {} session 0", p, g, n.key));
        std::map<std::string, std::vector<adapt::Dataset>> replay;
        for (std::size_t s = 1; s < days[pi].size(); ++s) {
          const std::string session = fmt::format("training{}", days[pi][s]);
          const auto target = load(session, "0,2", gestures, classes);
          const auto test = load(session, "3", gestures, classes);
          const adapt::Dataset te = labelled_only(test[ni].data, "training session cycle 3");
          for (const auto& m : methods) {
            const double a = run_one(m, n, *base, train[ni], classes.size(), source, target[ni], te, replay[m], opt, o, true);
            scores[pi][fmt::format("{} {} session {}", g, n.key, s)][m] = a;
            progress.step(fmt::format("P{} {} gestures {} session {} {}: {:.1f} %", p, g, n.key, s, m, 100 * a));
          }
        }
      }
    }
  });
  progress.finish();
  std::size_t most = 0;
  for (const auto& d : days) most = std::max(most, d.size());
  std::vector<std::pair<std::string, std::string>> groups;
  for (const auto& [g, _] : subsets)
    for (const auto& n : nets)
      for (std::size_t s = 0; s < most; ++s)
        groups.emplace_back(fmt::format("{} {} session {}", g, n.key, s),
                            fmt::format("{} gestures, {}, session {}", g, n.name, s));
  Report report;
  report_groups(report, "longterm3dc-offline", groups, scores, methods, "none",
                read_paper_table(o.paper_dir, "longterm3dc-offline"));
  report.write(o.out_dir, "longterm3dc-offline");
  return 0;
}

int run_longterm3dc_dynamic(const ProtocolOptions& o) {
  const std::vector<Net> nets = selected_nets(o.archs);
  std::vector<std::string> defaults = paper_methods;
  defaults.insert(defaults.end(), {"recalibration", "recalibration-scadann"});
  const std::vector<std::string> all = selected_methods(o, defaults);
  std::vector<std::string> methods;  // adapted from the Training0 model
  for (const auto& m : all)
    if (m.rfind("recalibration", 0) != 0) methods.push_back(m);
  const bool recal = std::find(all.begin(), all.end(), "recalibration") != all.end(),
             recal_scadann = std::find(all.begin(), all.end(), "recalibration-scadann") != all.end();
  const std::vector<int> participants = participants_of(o);
  std::vector<std::vector<int>> days(participants.size());
  std::size_t steps = 0;
  for (std::size_t i = 0; i < participants.size(); ++i) {
    days[i] = days_of(o, participants[i]);
    steps += nets.size() * days[i].size() * (2 * methods.size() + (recal ? 1 : 0) + (recal_scadann ? 1 : 0));
  }
  std::vector<Scores> scores(participants.size());
  Progress progress("longterm3dc-dynamic", steps);
  run_jobs(participants.size(), o.jobs, [&](std::size_t pi) {
    const int p = participants[pi];
    Loader load{o, p, {}};
    for (const auto& n : nets) load.sets.push_back(n.set);
    const auto train0 = load(fmt::format("training{}", days[pi][0]), "0,2,3", "", {});
    const std::vector<std::int32_t> classes = classes_of(train0[0]);
    for (std::size_t ni = 0; ni < nets.size(); ++ni) {
      const Net& n = nets[ni];
      std::shared_ptr<model::AdamState> opt;
      auto base = train_on(n, train0[ni], classes.size(), o, &opt);
      const adapt::Dataset source = labelled_only(train0[ni].data, "Training0");
      std::map<std::string, std::vector<adapt::Dataset>> replay_training, replay_evaluation;
      for (std::size_t d = 0; d < days[pi].size(); ++d) {
        // Evaluation sessions 2t and 2t+1 belong to Training<t>: the folder numbers, not d.
        const int t = days[pi][d];
        const auto first = load(fmt::format("evaluation{}", 2 * t), "", "", classes);
        const auto second = load(fmt::format("evaluation{}", 2 * t + 1), "", "", classes);
        const adapt::Dataset test = labelled_only(second[ni].data, "second evaluation recording");
        const auto training = d == 0 ? train0 : load(fmt::format("training{}", t), "0,2,3", "", classes);
        for (const auto& m : methods) {
          const std::string head = fmt::format("P{} {} day {} {}", p, n.key, d, m);
          // Day 0's training session is the source itself: only no calibration (as the paper).
          if (d > 0 || m == "none") {
            const double a = run_one(m, n, *base, train0[ni], classes.size(), source, training[ni], test,
                                     replay_training[m], opt, o, true);
            scores[pi][fmt::format("training {} session {}", n.key, d)][m] = a;
          }
          progress.step(head + " (training recording)");
          const double a = run_one(m, n, *base, train0[ni], classes.size(), source, first[ni], test,
                                   replay_evaluation[m], opt, o, false);
          scores[pi][fmt::format("evaluation {} session {}", n.key, d)][m] = a;
          progress.step(fmt::format("{} (first evaluation recording): {:.1f} %", head, 100 * a));
        }
        if (recal || recal_scadann) {
          // Recalibration: a model trained on this day's labelled training session; with SCADANN,
          // that model adapted to the first evaluation recording (its replay: that session only).
          std::shared_ptr<model::AdamState> ropt = opt;
          auto rnet = d == 0 ? copy_of(n, *base, train0[ni], classes.size(), o.seed)
                             : train_on(n, training[ni], classes.size(), o, &ropt);
          const adapt::Dataset rsource = labelled_only(training[ni].data, "training session");
          const std::string g = fmt::format("recalibration {} session {}", n.key, d);
          if (recal) {
            scores[pi][g]["recalibration"] = adapt::evaluate(*rnet, test).accuracy;
            progress.step(fmt::format("P{} {} day {} recalibration", p, n.key, d));
          }
          if (recal_scadann) {
            std::vector<adapt::Dataset> none;
            scores[pi][g]["recalibration-scadann"] = run_one("scadann", n, *rnet, training[ni], classes.size(), rsource,
                                                             first[ni], test, none, ropt, o, false);
            progress.step(fmt::format("P{} {} day {} recalibration-scadann", p, n.key, d));
          }
        }
      }
    }
  });
  progress.finish();
  std::size_t most = 0;
  for (const auto& d : days) most = std::max(most, d.size());
  const PaperTable paper = read_paper_table(o.paper_dir, "longterm3dc-dynamic");
  Report report;
  std::vector<std::pair<std::string, std::string>> groups;
  for (const auto& n : nets)
    for (std::size_t d = 0; d < most; ++d)
      groups.emplace_back(fmt::format("training {} session {}", n.key, d),
                          fmt::format("{}, session {}, adapted on its Training Recording", n.name, d));
  for (const auto& n : nets)
    for (std::size_t d = 0; d < most; ++d)
      groups.emplace_back(fmt::format("evaluation {} session {}", n.key, d),
                          fmt::format("{}, session {}, adapted on the first Evaluation Recording", n.name, d));
  report_groups(report, "longterm3dc-dynamic", groups, scores, methods, "none", paper);
  groups.clear();
  for (const auto& n : nets)
    for (std::size_t d = 0; d < most; ++d)
      groups.emplace_back(fmt::format("recalibration {} session {}", n.key, d),
                          fmt::format("{}, session {}, recalibrated on its Training Recording, with SCADANN on the first "
                                      "Evaluation Recording", n.name, d));
  report_groups(report, "longterm3dc-dynamic", groups, scores, {"recalibration", "recalibration-scadann"},
                "recalibration", paper);
  report.write(o.out_dir, "longterm3dc-dynamic");
  return 0;
}

}  // namespace myoflow::eval
