#pragma once
// The parameters of the features stage (`myoflow-features --help`, `--describe`), typed as
// runtime/params.hpp declares them, and the PipelineConfig they give.

#include <vector>

#include "myoflow/features/pipeline.hpp"
#include "myoflow/runtime/params.hpp"

namespace myoflow::features {

/// Every parameter of the stage but the node's own: its two ports, the sets and their options,
/// the windows, the reference filter, the plug-ins.
std::vector<runtime::ParamSpec> stage_params();
/// The pipeline's configuration from parsed parameters.
PipelineConfig pipeline_config(const runtime::Params& p);

}  // namespace myoflow::features
