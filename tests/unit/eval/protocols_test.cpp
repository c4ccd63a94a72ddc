// The offline protocols of myoflow::eval (protocols.hpp) in their quick mode, called as a
// library: on the bundled recording (real EMG of 3DC Participant1), the bundled Kanoga days, and
// trees in the datasets' layouts written from them. Each writes Markdown and CSV with the
// paper's column, and two jobs give the same tables as one for the same seed.

#include "../support/eval_output.hpp"
#include "myoflow/eval/protocols.hpp"

#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "myoflow/ingest/source.hpp"

namespace fs = std::filesystem;
using myoflow::test::csv_of;
using myoflow::test::slurp;
using myoflow::test::TempDir;

namespace {

// What every protocol run here shares: the --quick mode, the repository's paper tables, the
// seed; the tool's dispatch sets the same (tools/myoflow/evaluate_cmd.cpp).
myoflow::eval::ProtocolOptions quick(const std::string& data, const fs::path& out) {
  myoflow::eval::ProtocolOptions o;
  o.data = data;
  o.quick = true;
  o.max_epochs = 3;
  o.paper_dir = std::string(MYOFLOW_SOURCE_DIR) + "/tools/myoflow/paper";
  o.out_dir = out.string();
  return o;
}

/// A 3DC tree with two participants, both the bundled Participant1's train cycles 0-1 and test
/// cycle 0 (what --quick reads), so two jobs run at once on real EMG.
void write_two_participant_tree(const fs::path& root) {
  for (const char* split : {"train", "test"}) {
    const fs::path dir = root / "Participant1" / split / "EMG";
    fs::create_directories(dir);
    auto src = myoflow::ingest::open_source(fmt::format("bundled:?split={}&cycles={}", split,
                                                        std::string(split) == "train" ? "0,1" : "0"));
    while (auto rec = src->next()) {
      const unsigned cycle = rec->recording_id % 1000 / 100, gesture = rec->recording_id % 100;
      std::ofstream f(dir / fmt::format("3dc_EMG_gesture_{}_{}.txt", cycle, gesture));
      for (std::size_t s = 0; s < rec->n_samples(); ++s)
        for (std::uint32_t c = 0; c < rec->n_channels; ++c)
          f << fmt::format("{:.0f}{}", rec->at(s, c), c + 1 < rec->n_channels ? "," : "\n");
    }
  }
  fs::create_directory_symlink(root / "Participant1", root / "Participant2");
}

/// A tree in the Long-term 3DC layout made of real EMG: Participant1's Training0 is the bundled
/// train block and Training1 its test block (the first second of every file); Evaluation<E> is
/// one cycle of the test block played as one continuous recording (the first second of each
/// gesture, prompted at its start), sample i at 10:00:00 + i ms.
void write_longterm_tree(const fs::path& root) {
  const fs::path p = root / "Participant1";
  const std::size_t keep = 1000;
  for (int t = 0; t < 2; ++t) {
    const fs::path dir = p / fmt::format("Training{}", t) / "EMG";
    fs::create_directories(dir);
    auto src = myoflow::ingest::open_source(t == 0 ? "bundled:?split=train" : "bundled:?split=test");
    while (auto rec = src->next()) {
      std::ofstream f(dir / fmt::format("3dc_EMG_gesture_{}_{}.txt", rec->recording_id % 1000 / 100, rec->recording_id % 100));
      for (std::size_t s = 0; s < std::min(keep, rec->n_samples()); ++s)
        for (std::uint32_t c = 0; c < rec->n_channels; ++c)
          f << fmt::format("{:.0f}{}", rec->at(s, c), c + 1 < rec->n_channels ? "," : "\n");
    }
  }
  const auto iso = [](std::size_t ms) {
    return fmt::format("2019-05-01 10:{:02}:{:02}.{:03}", ms / 60000, ms / 1000 % 60, ms % 1000);
  };
  for (int e = 0; e < 4; ++e) {
    const fs::path dir = p / fmt::format("Evaluation{}", e);
    fs::create_directories(dir);
    std::ofstream emg(dir / "3dc_EMG_gesture.txt"), ts(dir / "3dc_EMG_Timestamp_gesture.txt"),
        prompts(dir / "timestamps.txt"), asked(dir / "gesture_asked.txt");
    auto src = myoflow::ingest::open_source(fmt::format("bundled:?split=test&cycles={}", e));
    std::size_t n = 0;
    while (auto rec = src->next()) {
      prompts << iso(n) << "\n";
      asked << rec->recording_id % 100 << ".0\n";
      for (std::size_t s = 0; s < std::min(keep, rec->n_samples()); ++s, ++n) {
        for (std::uint32_t c = 0; c < rec->n_channels; ++c)
          emg << fmt::format("{:.0f}{}", rec->at(s, c), c + 1 < rec->n_channels ? "," : "\n");
        ts << iso(n) << "\n";
      }
    }
  }
}

}  // namespace

TEST_SUITE("eval.protocols") {

TEST_CASE("the eval protocol 3dc-within in its quick mode on the bundled recording writes both tables with the paper's column") {
  TempDir t("eval-quick");
  auto o = quick("bundled", t.path / "out");
  o.seed = 3;
  REQUIRE(myoflow::eval::run_3dc_within(o) == 0);
  const std::string md = slurp(t.path / "out" / "3dc-within.md"), csv = csv_of(t.path / "out", "3dc-within");
  REQUIRE(!md.empty());
  REQUIRE(!csv.empty());
  CHECK(csv.rfind("table,row,column,value\n", 0) == 0);
  for (const char* g : {"11 gestures", "7 gestures"}) {
    CHECK(md.find(fmt::format("3dc-within, {}: test accuracy per participant", g)) != std::string::npos);
    CHECK(md.find(fmt::format("3dc-within, {}: over participants", g)) != std::string::npos);
  }
  // Every classifier of the appendix table, our statistics, and the paper's figures beside them.
  for (const char* row : {"ConvNet (spectrogram)", "TSD DNN", "LDA on TD", "LDA on NinaPro", "LDA on SampEn pipeline",
                          "LDA on LSF9", "LDA on TDPSD", "LDA on TSD"})
    CHECK(md.find(fmt::format("| {} |", row)) != std::string::npos);
  for (const char* col : {"| mean | STD | Friedman rank |", "Cohen's dz", "paper mean", "paper H0 (p)"})
    CHECK(md.find(col) != std::string::npos);
  CHECK(md.find("| LDA on TSD | ") != std::string::npos);
  CHECK(md.find("| 91.03 | 8.73 | 1.61 | 0 (<0.00001) |") != std::string::npos);  // the paper's 11-gesture TSD
  CHECK(csv.find(",P1,") != std::string::npos);
  CHECK(csv.find(",paper mean,93.13\n") != std::string::npos);  // the paper's 7-gesture ConvNet
}

TEST_CASE("the eval protocol 3dc-within gives the same tables with two jobs as with one") {
  TempDir t("eval-jobs");
  write_two_participant_tree(t.path / "3dc");
  const auto run = [&](int jobs) {
    const fs::path out = t.path / fmt::format("out{}", jobs);
    auto o = quick((t.path / "3dc").string(), out);
    o.participants = {1, 2};
    o.lists_given = o.participants_given = true;
    o.archs = {"convnet", "tsd-dnn", "lda-tsd"};
    o.seed = 5;
    o.jobs = jobs;
    REQUIRE(myoflow::eval::run_3dc_within(o) == 0);
    return csv_of(out, "3dc-within");
  };
  const std::string one = run(1), two = run(2);
  CHECK(one.find(",P2,") != std::string::npos);
  CHECK(one == two);
}

TEST_CASE("the eval protocol kanoga-crossday in its quick mode runs on the bundled Kanoga subject with every method and the statistics") {
  TempDir t("eval-kanoga");
  REQUIRE(myoflow::eval::run_kanoga_crossday(quick(std::string(MYOFLOW_SOURCE_DIR) + "/data/bundled/kanoga", t.path / "out")) == 0);
  const std::string md = slurp(t.path / "out" / "kanoga-crossday.md");
  CHECK(md.find("| | all days | placement as day 1 | other placement |") != std::string::npos);
  CHECK(md.find("| | d2 | d3 | mean |") != std::string::npos);
  CHECK(md.find("against no calibration — 2 blocks") != std::string::npos);
  for (const char* m : {"none", "recalibration", "adabn", "dann", "vada", "dirt-t", "mv", "scadann"})
    CHECK(md.find(fmt::format("| {} | ", m)) != std::string::npos);
  CHECK(slurp(t.path / "out" / "kanoga-crossday.csv").find("per block,scadann,1,") != std::string::npos);
}

TEST_CASE("the eval protocol longterm3dc-offline in its quick mode runs end to end on a Long-term 3DC tree and lays out the paper's tables") {
  TempDir t("eval-lt-offline");
  write_longterm_tree(t.path / "lt");
  auto o = quick((t.path / "lt").string(), t.path / "out");
  o.methods = {"none", "adabn", "mv", "scadann"};
  REQUIRE(myoflow::eval::run_longterm3dc_offline(o) == 0);
  const std::string md = slurp(t.path / "out" / "longterm3dc-offline.md");
  for (const char* g : {"11", "7"})
    for (const char* n : {"Spectrogram ConvNet", "TSD DNN"})
      for (int s : {0, 1})
        CHECK(md.find(fmt::format("longterm3dc-offline: {} gestures, {}, session {} (%) — 1 blocks", g, n, s)) !=
              std::string::npos);
  CHECK(md.find("| scadann | ") != std::string::npos);
  CHECK(md.find("paper mean") != std::string::npos);
  CHECK(md.find("| 75.50 | 25.41 | 2.48 | 0 (0.00305) | 0.52 |") != std::string::npos);  // 7 gestures, ConvNet, session 1
  CHECK(slurp(t.path / "out" / "longterm3dc-offline.csv").find(",scadann,") != std::string::npos);
}

TEST_CASE("the eval protocol longterm3dc-dynamic in its quick mode runs end to end on a Long-term 3DC tree and lays out the paper's tables") {
  TempDir t("eval-lt-dynamic");
  write_longterm_tree(t.path / "lt");
  auto o = quick((t.path / "lt").string(), t.path / "out");
  o.archs = {"tsd-dnn"};
  o.methods = {"none", "adabn", "scadann", "recalibration", "recalibration-scadann"};
  REQUIRE(myoflow::eval::run_longterm3dc_dynamic(o) == 0);
  const std::string md = slurp(t.path / "out" / "longterm3dc-dynamic.md");
  for (int d : {0, 1}) {
    CHECK(md.find(fmt::format("TSD DNN, session {}, adapted on its Training Recording", d)) != std::string::npos);
    CHECK(md.find(fmt::format("TSD DNN, session {}, adapted on the first Evaluation Recording", d)) != std::string::npos);
  }
  CHECK(md.find("TSD DNN, session 1, recalibrated on its Training Recording, with SCADANN on the first Evaluation "
                "Recording") != std::string::npos);
  CHECK(md.find("| recalibration-scadann | ") != std::string::npos);
  CHECK(md.find("| 58.34 | 11.82 | – | 0 (0.00014) | 1.25 |") != std::string::npos);  // the paper's TSD recal. SCADANN, session 1
}

}  // TEST_SUITE
