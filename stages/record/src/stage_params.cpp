// The record stage's parameters and the description it writes into each segment (stage_params.hpp).

#include "myoflow/record/stage_params.hpp"

#include <unistd.h>

#include <algorithm>

#include <fmt/format.h>

#include "myoflow/record/writer.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::record {

using runtime::ParamChoice;
using runtime::ParamSpec;
using runtime::Params;
using runtime::Range;
using runtime::port_params;
using runtime::read_file;

namespace {

std::vector<ParamChoice> type_choices() {
  std::vector<ParamChoice> c;
  msg::for_each_topic_type([&]<class T>() { c.push_back({std::string(msg::TypeTraits<T>::name), "a topic of that type"}); });
  return c;
}

}  // namespace

std::vector<ParamSpec> stage_params() {
  std::vector<ParamSpec> s;
  for (int i = 0; i < max_inputs; ++i) {
    const std::string port = fmt::format("in{}", i);
    auto p = port_params(port, i == 0 ? "raw" : "", fmt::format("topic to record{}", i == 0 ? "" : "; empty: none"),
                         "in", "$" + port + ".type");
    for (auto& q : p)
      if (q.key == port + ".depth") q.default_value = "64";  // the disk's hiccups wait here, not in drops
    s.insert(s.end(), p.begin(), p.end());
    s.push_back(ParamSpec::choice(port + ".type", "SampleBlock", type_choices(), "type of " + port));
  }
  s.push_back({"dir", "recording", "folder of the segments (created if missing)"});
  s.push_back({"file_name", "rec", "segment name: <dir>/<file_name>-<NNNNNN>.myorec"});
  s.push_back({"fsync", "interval:1000", "when to fdatasync: none, every:<n messages>, interval:<ms>"});
  s.push_back(ParamSpec::real("rotate_mb", 256, Range::at_least(0),
                              "start a new segment before one grows past this many MiB; 0 = never"));
  s.push_back(ParamSpec::real("rotate_s", 0, Range::at_least(0), "start a new segment after this many seconds; 0 = never"));
  s.push_back(ParamSpec::integer("index_every", 256, Range::closed(1, record::max_index_every), "messages per index record"));
  s.push_back({"graph", "", "graph file to copy into each segment's header (its description)"});
  s.push_back(ParamSpec::flag("stop_at_end", true, "stop once every input has delivered its end of stream"));
  return s;
}

std::string recording_description(const Params& params, std::string_view node_name, std::uint16_t stage_id,
                                  const std::vector<ParamSpec>& sp) {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  std::string t = fmt::format("writer: myoflow-record\nnode: {}\nstage_id: {}\nhost: {}\npid: {}\nparams:\n", node_name,
                              stage_id, host, getpid());
  for (const auto& s : sp) {
    const std::string port = s.key.substr(0, s.key.find('.'));  // inN.*: only the ports in use
    if (port.size() == 3 && port[0] == 'i' && port[1] == 'n' && params.str(port).empty()) continue;
    if (!params.str(s.key).empty()) t += fmt::format("  {}: {}\n", s.key, params.str(s.key));
  }
  if (const std::string& g = params.str("graph"); !g.empty()) {
    std::string text;
    try {
      text = read_file(g);
    } catch (const std::exception& e) {
      throw Error(Exit::usage, "graph={}: cannot read it to describe the recording: {}", g, e.what());
    }
    t += fmt::format("graph_file: {}\ngraph: |\n", g);
    std::size_t start = 0;
    while (start < text.size()) {
      const auto end = std::min(text.find('\n', start), text.size());
      t += "  " + text.substr(start, end - start) + "\n";
      start = end + 1;
    }
  }
  return t;
}

}  // namespace myoflow::record
