#pragma once
// `myoflow graph check`: everything that can be known wrong about a graph before a process
// starts, each with the file, line and key it concerns.
//   - a stage that does not exist (no myoflow-<stage> beside the tool), a parameter it does not take,
//     a value not of its parameter's kind, outside its range or not one of its choices;
//   - an input whose topic no node produces, a topic produced twice, a producer and a consumer of
//     different types, transports or overflow policies (iceoryx does not connect a blocking
//     subscriber to a dropping publisher; DDS cannot block);
//   - depths outside 1..256, a cycle among data edges (model updates may flow back);
//   - two nodes with the same id;
//   - on a graph of several hosts (settings.hosts), an iox edge between nodes on different hosts
//     (iceoryx is shared memory, one machine): such an edge must be dds.
//   - settings.log_dir / settings.data_dir naming a file, a ${...} other than ${data_dir} in a
//     parameter, ${data_dir} in a graph without settings.data_dir (the parameters are checked
//     with ${data_dir} substituted; whether the folders exist here is the preflight's question).
// Stages describe themselves (`myoflow-<stage> --describe`), so a new stage or parameter needs
// no change here.

#include <map>
#include <string>
#include <vector>

#include "myoflow/pipeline/graph.hpp"
#include "myoflow/runtime/params.hpp"

namespace myoflow::pipeline {

/// A stage's parameter as its --describe states it: the stage's own ParamSpec.
using StageParam = runtime::ParamSpec;
struct StageInfo {
  std::string name;  // "myoflow-filter"
  std::string summary;
  std::vector<StageParam> params;
  const StageParam* param(const std::string& key) const noexcept;
};

/// The description a stage executable prints with --describe; throws Error if it cannot run.
StageInfo describe_stage(const std::string& executable);
/// That description from its text (tab-separated "stage", "param" and "choice" lines, as
/// runtime::Params::describe writes them); executable names it in messages. Throws Error(config)
/// if the text names no stage or a line is malformed.
StageInfo parse_description(const std::string& text, const std::string& executable);
/// Stage name -> executable path, for every myoflow-<stage> in bin_dir.
std::map<std::string, std::string> find_stages(const std::string& bin_dir);

struct Diagnostic {
  Place place;
  std::string message;
  std::string text() const;  // "file:line:col: message"
};

/// An edge of the checked graph: producer node/port -> consumer node/port on a topic.
struct Edge {
  std::string topic, type, transport;
  std::string from_node, from_port, to_node, to_port;
};

/// A port of a node, connected or not (an output nobody reads still loans chunks).
struct PortUse {
  std::string node, port, topic, type, transport;
  bool input = false;
  int depth = 16;
};

struct CheckResult {
  std::vector<Diagnostic> errors;
  std::vector<Edge> edges;
  std::vector<PortUse> ports;
  std::map<std::string, StageInfo> stages;  // by node id
  bool ok() const noexcept { return errors.empty(); }
};

/// Checks g against the stage executables in bin_dir.
CheckResult check_graph(const Graph& g, const std::string& bin_dir);
/// The same, for a graph about to run: throws Error(usage) naming every problem if it does not check.
CheckResult checked_graph(const Graph& g, const std::string& bin_dir);
/// The same checks against the stages given (stage name -> description), starting no process;
/// a stage not in the map is unknown. For tests and the fuzz target.
CheckResult check_graph(const Graph& g, const std::map<std::string, StageInfo>& stages);

/// The graph in Graphviz dot: a box per node, an arrow per edge labelled topic : type (transport).
std::string to_dot(const Graph& g, const CheckResult& checked);

}  // namespace myoflow::pipeline
