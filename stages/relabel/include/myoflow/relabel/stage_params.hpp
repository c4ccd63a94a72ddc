#pragma once
// The parameters of the relabel stage (`myoflow-relabel --help`, `--describe`), typed as
// runtime/params.hpp declares them.

#include <vector>

#include "myoflow/runtime/params.hpp"

namespace myoflow::relabel {

/// Every parameter of the stage but the node's own (runtime/node.hpp): its two ports, the method (heuristic or mv) with its lengths, the hop and the scope.
std::vector<runtime::ParamSpec> stage_params();

}  // namespace myoflow::relabel
