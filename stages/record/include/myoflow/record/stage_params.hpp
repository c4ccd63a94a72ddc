#pragma once
// The parameters of the record stage (`myoflow-record --help`, `--describe`), typed as
// runtime/params.hpp declares them, and the text a recording's header carries about its writer.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/runtime/params.hpp"

namespace myoflow::record {

/// Inputs in0..in6. One more and a node's StageStats (8 ports, its own stats output among them)
/// would leave an input out.
inline constexpr int max_inputs = 7;

/// Every parameter of the stage but the node's own: the inputs and their types (every topic
/// type), the folder and segment name, fsync, rotation, the index, the graph file.
std::vector<runtime::ParamSpec> stage_params();

/// The header's description: who wrote the recording (node, stage id, host, pid), with which
/// parameters (the ports in use only), and the graph file it ran in, copied. Throws
/// Error(usage) if graph= names a file it cannot read.
std::string recording_description(const runtime::Params& params, std::string_view node_name, std::uint16_t stage_id,
                                  const std::vector<runtime::ParamSpec>& specs);

}  // namespace myoflow::record
