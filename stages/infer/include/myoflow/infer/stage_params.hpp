#pragma once
// The parameters of the infer stage (`myoflow-infer --help`, `--describe`), typed as
// runtime/params.hpp declares them.

#include <vector>

#include "myoflow/runtime/params.hpp"

namespace myoflow::infer {

/// Every parameter of the stage but the node's own (runtime/node.hpp): its three ports, the model file, reject_below and the vote.
std::vector<runtime::ParamSpec> stage_params();

}  // namespace myoflow::infer
