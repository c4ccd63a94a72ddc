// `myoflow eval <protocol>` (also `myoflow evaluate --protocol`): the fixed protocols of DESIGN
// section 9. The offline ones are the evaluation library's (myoflow/eval/protocols.hpp), the
// live one is eval_live.cpp; this file checks the options, finds the repository's paper tables
// and bundled data, and dispatches.

#include <fmt/format.h>

#include "commands.hpp"
#include "eval_protocols.hpp"
#include "myoflow/model/threads.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::tool {

const std::vector<std::string>& protocol_names() {
  static const std::vector<std::string> names = {"3dc-within", "kanoga-crossday", "kanoga-live", "longterm3dc-offline",
                                                 "longterm3dc-dynamic"};
  return names;
}

int run_evaluate(const EvaluateOptions& given) {
  EvaluateOptions o = given;
  if (o.data.empty()) throw Error(Exit::usage, "--data is required: the dataset's root folder (or `bundled` for 3dc-within)");
  if (o.jobs < 1) throw Error(Exit::usage, "--jobs {}: at least 1", o.jobs);
  if (o.quick && o.max_epochs == 0) o.max_epochs = 3;
  if (o.paper_dir.empty()) o.paper_dir = MYOFLOW_PAPER_DIR;
  // Two jobs already fill the two cores: each network's products stay on its job's thread. The
  // thread count changes speed only (threads.hpp: bit-identical results).
  model::set_threads(o.jobs >= 2 ? 1 : 2);
  if (o.data == "bundled" && o.protocol.rfind("kanoga-", 0) == 0) o.data = MYOFLOW_BUNDLED_KANOGA;  // days 1-3
  if (o.protocol == "3dc-within") return eval::run_3dc_within(o);
  if (o.protocol == "kanoga-crossday") return eval::run_kanoga_crossday(o);
  if (o.protocol == "kanoga-live") return run_kanoga_live(o);
  if (o.protocol == "longterm3dc-offline") return eval::run_longterm3dc_offline(o);
  if (o.protocol == "longterm3dc-dynamic") return eval::run_longterm3dc_dynamic(o);
  throw Error(Exit::usage, "protocol {} is not one of {}", o.protocol, fmt::join(protocol_names(), ", "));
}

}  // namespace myoflow::tool
