#pragma once
// The parameters of the adapt stage (`myoflow-adapt --help`, `--describe`), typed as
// runtime/params.hpp declares them, and the OnlineLoopConfig they give. Kept with the library
// so that the stage's main is glue and a test can build the loop's configuration from words.

#include <vector>

#include "myoflow/adapt/online_loop.hpp"
#include "myoflow/runtime/params.hpp"

namespace myoflow::adapt {

/// Every parameter of the stage but the node's own (runtime/node.hpp): its five ports, the
/// store, the method (choices from registry.hpp), the policy, the first response, the session
/// detector, the guard and SCADANN's lengths.
std::vector<runtime::ParamSpec> stage_params();
/// The loop's configuration from parsed parameters; throws Error(usage) for a policy or a
/// detect_sessions value it cannot read.
OnlineLoopConfig loop_config(const runtime::Params& p);

}  // namespace myoflow::adapt
