#pragma once
// The Long-term 3DC protocols of `myoflow eval` (eval_longterm.cpp); the others are in
// evaluate_cmd.cpp, which dispatches.

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "myoflow/eval/jobs.hpp"

namespace myoflow::tool {

/// The paper's offline tables: per participant, train on Training0 (cycles 0 and 2; cycle 1 is
/// the maximal-effort cycle the authors leave out), test every training session on cycle 3;
/// sessions 1.. are adapted to from their cycles 0 and 2 without labels, each method starting
/// from the session-0 model; ConvNet and TSD DNN, 11 and 7 gestures.
int run_longterm3dc_offline(const EvaluateOptions& o);

/// The paper's dynamic tables (11 gestures): per participant and day d, test on Evaluation2d+1;
/// adapt without labels either on Training<d> (cycles 0, 2, 3) or on Evaluation2d, from the
/// Training0 model; and recalibration (trained on Training<d>) with and without SCADANN on
/// Evaluation2d.
int run_longterm3dc_dynamic(const EvaluateOptions& o);

/// One kanoga subject's offline figures (kanoga-crossday, evaluate_cmd.cpp): method -> one test
/// accuracy per day; pseudo-label (retention, accuracy) per day for the methods that make them.
struct SubjectResult {
  std::map<std::string, std::vector<double>> acc;
  std::map<std::string, std::vector<std::uint64_t>> confusion;  // summed over the days (adapt::Evaluation's layout)
  std::vector<std::int32_t> classes;                            // the gesture ids the confusion rows are
  std::map<std::string, std::vector<std::pair<double, double>>> quality;
};
SubjectResult kanoga_subject(const EvaluateOptions& o, const std::vector<std::string>& methods, const std::vector<int>& days,
                             int subject, eval::Progress& progress);

/// The live protocol (eval_live.cpp): the real process graph through each subject's days in
/// order, a session per day, the static model beside it; per day static, served, the offline
/// same-day result of the same method and recalibration.
int run_kanoga_live(const EvaluateOptions& o);

}  // namespace myoflow::tool
