#pragma once
// The offline evaluation protocols of `myoflow eval` (DESIGN section 9), as functions: each loads
// its dataset with the stage libraries (data.hpp), runs every method of the table on every
// participant over Options::jobs worker threads (jobs.hpp), and prints and writes its tables
// (report.hpp: Markdown, a CSV of every figure, SVG figures) under out_dir. The results do not
// depend on jobs. Labels of an adaptation stream are read only to report pseudo-label quality,
// after the method has run. The live protocol (kanoga-live) runs the process graph of
// `myoflow demo` and is the tool's (tools/myoflow/eval_live.cpp); it reads kanoga_subject for
// its offline column.

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "myoflow/eval/jobs.hpp"

namespace myoflow::eval {

struct ProtocolOptions {
  std::string protocol = "kanoga-crossday";  // which one (the tool dispatches on it)
  std::string data;                          // the dataset's root folder (3dc-within: or a bundle)
  std::vector<int> participants = {1, 2, 3, 4, 5};          // 3dc-within
  std::vector<std::string> archs;                           // 3dc-within (default: every classifier)
  std::vector<int> subjects = {1, 2, 3};                    // kanoga-crossday
  std::vector<int> days = {2, 3, 5, 8, 12, 16, 20, 25, 30};  // kanoga-crossday
  std::vector<std::string> methods;                         // kanoga-crossday (default: all)
  std::uint64_t seed = 1;
  int max_epochs = 0;
  bool quick = false;  // one participant, few cycles/days, 3 epochs: seconds, for CI
  bool lists_given = false;  // --participants/--subjects/--days given: --quick keeps them (else it takes the first)
  bool participants_given = false;  // longterm3dc: --participants given (else every folder found)
  int jobs = 2;        // participants run in parallel on this many threads (same results)
  std::string paper_dir;  // the paper's tables (<protocol>.csv); "": none printed beside ours
  std::string out_dir = "results/evaluate";
  std::string pace = "x4";                   // kanoga-live: the ingest's pace
  std::string policy = "start:10,every:5";   // kanoga-live: adapt.policy
  std::vector<std::string> adapt_params;     // kanoga-live: more adapt parameters, key=value
};

/// 3dc-within, per participant: train on `train` (all cycles; a seeded 10 % for early stopping),
/// test on `test`; reference filter mode; ConvNet on spectrograms, TSD DNN on TSD, LDA on each of
/// the paper's appendix feature sets; 11 gestures and the 7-gesture subset.
int run_3dc_within(const ProtocolOptions& o);

/// kanoga-crossday, per subject: day 1 (all trials) is the labelled source; for each later day
/// the unlabelled stream is T1 then T2 (each trial's 8 motions in a seeded random order), the
/// test stream T3 then T4; 150 ms / 50 ms windows at 200 Hz, no filter, TSD DNN; every method,
/// with pseudo-label accuracy and retention.
int run_kanoga_crossday(const ProtocolOptions& o);

/// The paper's offline tables: per participant, train on Training0 (cycles 0 and 2; cycle 1 is
/// the maximal-effort cycle the authors leave out), test every training session on cycle 3;
/// sessions 1.. are adapted to from their cycles 0 and 2 without labels, each method starting
/// from the session-0 model; ConvNet and TSD DNN, 11 and 7 gestures.
int run_longterm3dc_offline(const ProtocolOptions& o);

/// The paper's dynamic tables (11 gestures): per participant and day d, test on Evaluation2d+1;
/// adapt without labels either on Training<d> (cycles 0, 2, 3) or on Evaluation2d, from the
/// Training0 model; and recalibration (trained on Training<d>) with and without SCADANN on
/// Evaluation2d.
int run_longterm3dc_dynamic(const ProtocolOptions& o);

/// One kanoga subject's offline figures: method -> one test accuracy per day; pseudo-label
/// (retention, accuracy) per day for the methods that make them.
struct SubjectResult {
  std::map<std::string, std::vector<double>> acc;
  std::map<std::string, std::vector<std::uint64_t>> confusion;  // summed over the days (adapt::Evaluation's layout)
  std::vector<std::int32_t> classes;                            // the gesture ids the confusion rows are
  std::map<std::string, std::vector<std::pair<double, double>>> quality;
};
SubjectResult kanoga_subject(const ProtocolOptions& o, const std::vector<std::string>& methods, const std::vector<int>& days,
                             int subject, Progress& progress);

}  // namespace myoflow::eval
