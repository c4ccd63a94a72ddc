#pragma once
// The live protocol of `myoflow eval` (eval_live.cpp); the offline ones are eval's
// (myoflow/eval/protocols.hpp).

#include "commands.hpp"

namespace myoflow::tool {

/// The live protocol: the real process graph through each subject's days in order, a session per
/// day, the static model beside it; per day static, served, the offline same-day result of the
/// same method (eval::kanoga_subject) and recalibration.
int run_kanoga_live(const EvaluateOptions& o);

}  // namespace myoflow::tool
