#pragma once
// The parameters of the sink stage (`myoflow-sink --help`, `--describe`), typed as
// runtime/params.hpp declares them.

#include <vector>

#include "myoflow/runtime/params.hpp"

namespace myoflow::sink {

/// Every parameter of the stage but the node's own (runtime/node.hpp): its input, the input's type, count, reporting, dumps and trace records.
std::vector<runtime::ParamSpec> stage_params();

}  // namespace myoflow::sink
